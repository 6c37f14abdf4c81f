"""The study (PPO continued, HRE and RLHG from one pretrained agent, several seeds, scripted and cloned partners):
its runs (:mod:`.runs`), summary (:mod:`.summary`), results page (:mod:`.report`), command line (:mod:`.cli`,
``scripts/study.py``) and diagnostics (:mod:`.diagnostics`). It imports :mod:`wrappers`; the core does not."""
