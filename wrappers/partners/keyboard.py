"""A person at the keyboard as the partner in the human's seat (see ``scripts/play.py``).

The partner does not poll pygame itself: the game loop passes it every pygame event
(:meth:`KeyboardPartner.handle_event`), so keys can also come from events posted to pygame's queue
(the headless tests do that). Each step the action is that of the most recently pressed key that
is held, or was tapped since the last step (a press and release between two steps still counts).
"""

from __future__ import annotations

from typing import Any

from wrappers.partners.scripted import (
    KAZ_ATTACK,
    KAZ_BACKWARD,
    KAZ_FORWARD,
    KAZ_NONE,
    KAZ_TURN_CCW,
    KAZ_TURN_CW,
    MPE_DOWN,
    MPE_LEFT,
    MPE_NOOP,
    MPE_RIGHT,
    MPE_UP,
)

#: key name (``pygame.key.key_code`` names) -> action, and the action when no key is pressed
KEY_MAPS: dict[str, tuple[dict[str, int], int]] = {
    # KAZ archer: up/down walk, left/right turn (right = clockwise on screen), space shoots
    "kaz": (
        {
            "up": KAZ_FORWARD,
            "w": KAZ_FORWARD,
            "down": KAZ_BACKWARD,
            "s": KAZ_BACKWARD,
            "left": KAZ_TURN_CCW,
            "a": KAZ_TURN_CCW,
            "right": KAZ_TURN_CW,
            "d": KAZ_TURN_CW,
            "space": KAZ_ATTACK,
        },
        KAZ_NONE,
    ),
    # MPE predator (Tag) / Spread agent: arrows or WASD move (+y is up on screen)
    "tag": (
        {
            "up": MPE_UP,
            "w": MPE_UP,
            "down": MPE_DOWN,
            "s": MPE_DOWN,
            "left": MPE_LEFT,
            "a": MPE_LEFT,
            "right": MPE_RIGHT,
            "d": MPE_RIGHT,
        },
        MPE_NOOP,
    ),
}
KEY_MAPS["spread"] = KEY_MAPS["tag"]

#: one line per game for the on-screen help
KEY_HELP = {
    "kaz": "arrows/WASD: up/down walk, left/right turn, SPACE shoots",
    "tag": "arrows/WASD: move",
    "spread": "arrows/WASD: move",
}


class KeyboardPartner:
    """Plays the human's seat from keyboard events.

    :param game: ``"kaz"``, ``"tag"`` or ``"spread"`` (selects the key map)
    """

    def __init__(self, game: str) -> None:
        import pygame  # local: only the keyboard partner needs pygame's key codes

        if game not in KEY_MAPS:
            raise ValueError(f"No key map for game {game!r}: expected one of {sorted(KEY_MAPS)}")
        names, self.idle_action = KEY_MAPS[game]
        self.game = game
        self.key_actions = {pygame.key.key_code(name): action for name, action in names.items()}
        self._held: set[int] = set()  # keys held now
        self._tapped: set[int] = set()  # keys pressed since the last step
        self._pressed_at: dict[int, int] = {}  # key -> press counter of its latest press
        self.n_key_presses = 0

    def reset(self, seed: int | None = None) -> None:
        """Forget held keys (a new episode starts with no key pressed)."""
        self._held.clear()
        self._tapped.clear()

    def handle_event(self, event: Any) -> None:
        """Update the key state from a pygame event (others are ignored)."""
        import pygame

        key = getattr(event, "key", None)
        if key not in self.key_actions:
            return
        if event.type == pygame.KEYDOWN:
            self._held.add(key)
            self._tapped.add(key)
            self.n_key_presses += 1
            self._pressed_at[key] = self.n_key_presses
        elif event.type == pygame.KEYUP:
            self._held.discard(key)

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        candidates = self._held | self._tapped
        self._tapped = set()
        if not candidates:
            return self.idle_action
        # the latest press wins (e.g. a tap of SPACE while holding LEFT shoots once)
        return self.key_actions[max(candidates, key=self._pressed_at.__getitem__)]

    def __repr__(self) -> str:
        return f"KeyboardPartner(game={self.game!r})"
