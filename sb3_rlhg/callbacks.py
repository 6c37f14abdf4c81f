"""Callbacks for long runs."""

from stable_baselines3.common.callbacks import ProgressBarCallback


class LabelledProgressBar(ProgressBarCallback):
    """SB3's progress bar (tqdm and rich) with a label, so that the bars of a pipeline say which stage is running.

    :param description: the label shown before the bar
    """

    def __init__(self, description: str) -> None:
        super().__init__()
        self.description = description

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self.pbar.set_description(self.description)
