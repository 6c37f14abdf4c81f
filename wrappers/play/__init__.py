"""People in the human's seat: a keyboard session beside an agent drawn blind (:mod:`.session`, ``scripts/play.py``)
and the table of many sessions (:mod:`.sessions`, ``scripts/summarize_sessions.py``)."""
