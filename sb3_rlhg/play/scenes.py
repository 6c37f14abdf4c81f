"""What the browser draws: a compact scene of the game's state, instead of rendered frames.

A frame of KAZ is 1280x720 pixels; its scene is a few dozen numbers, so one server can run many
participants' games at once and the page draws them on a canvas. A scene is JSON::

    {"w": 700, "h": 700, "bg": "#f0f0f0", "you": [x, y, r] or null, "shapes": [...]}

with shapes ``["c", x, y, r, color]`` (disc), ``["o", x, y, r, color, width]`` (ring),
``["r", x, y, w, h, color]`` (rectangle), ``["l", x1, y1, x2, y2, color, width]`` (line) and
``["t", x, y, text, color, size]`` (text), in the scene's pixels (y down). ``you`` marks the human's
seat (the page rings it, as ``scripts/play.py`` does).
"""

from __future__ import annotations

from typing import Any

import numpy as np

Shape = list[Any]


def _hex(rgb: Any) -> str:
    r, g, b = (int(np.clip(c, 0, 255)) for c in rgb)
    return f"#{r:02x}{g:02x}{b:02x}"


#: mpe2's camera: the arena [-1, 1] fills 90 % of the picture, and an entity of size ``s`` is a disc of ``350 s`` pixels
_MPE_FILL, _MPE_DISC = 0.9, 350.0


def _mpe_view(raw: Any) -> tuple[Any, float]:
    """World (x, y) -> pixels that keep every entity in view, and the zoom (1: mpe2's own scale).

    mpe2's camera scales the positions to the farthest entity but draws the discs at a fixed size: once one agent
    wanders off (Tag's world is unbounded), the others shrink to the centre and hide under the obstacle. This view
    fits the bounding box of all the discs, never smaller than the arena [-1, 1] (so the picture holds still while
    everyone is in it), centres it, and scales positions and sizes alike: discs overlap in the picture only where
    they overlap in the world.
    """
    entities = raw.world.entities
    pos = np.array([e.state.p_pos for e in entities], dtype=float)
    size = np.array([e.size for e in entities], dtype=float)[:, None]
    low = np.minimum((pos - size).min(axis=0), -1.0)
    high = np.maximum((pos + size).max(axis=0), 1.0)
    centre = (low + high) / 2
    scale = _MPE_FILL * min(raw.width / (high[0] - low[0]), raw.height / (high[1] - low[1]))
    zoom = scale / (_MPE_FILL * min(raw.width, raw.height) / 2)

    def to_px(p: Any) -> tuple[float, float]:
        return float(raw.width / 2 + (p[0] - centre[0]) * scale), float(raw.height / 2 - (p[1] - centre[1]) * scale)

    return to_px, zoom


def _mpe_radius(entity: Any, zoom: float) -> float:
    return float(max(3.0, entity.size * _MPE_DISC * zoom))


def seat_marker(embedded: Any) -> tuple[float, float, float] | None:
    """Where the human's seat is in the game's picture, (x, y, radius) in pixels; None if it is gone."""
    seat, raw = embedded.human_seat, embedded.game.env.unwrapped
    name = embedded.game.name
    if name == "kaz":
        player = raw.agent_map[seat]
        if not player.is_alive:
            return None
        return float(player.rect.centerx), float(player.rect.centery), 26.0
    if name == "overcooked":
        x, y = raw.state_.players[_overcooked_index(seat) ^ int(raw.swapped)].position
        return (x + 0.5) * _CELL, (y + 0.5) * _CELL, _CELL * 0.45
    to_px, zoom = _mpe_view(raw)
    entity = next(e for e in raw.world.entities if e.name == seat)
    return (*to_px(entity.state.p_pos), float(max(4.0, 18.0 * zoom)))  # inside the disc, as the page rings it


def _mpe_scene(raw: Any) -> dict[str, Any]:
    to_px, zoom = _mpe_view(raw)
    shapes: list[Shape] = []
    for entity in raw.world.entities:
        x, y = to_px(entity.state.p_pos)
        # as mpe2 draws them (a disc of radius size * 350 pixels, in its colour * 200), at the view's zoom
        radius = round(_mpe_radius(entity, zoom), 1)
        shapes.append(["c", round(x, 1), round(y, 1), radius, _hex(np.asarray(entity.color) * 200)])
    return {"w": raw.width, "h": raw.height, "bg": "#ffffff", "shapes": shapes}


def _kaz_scene(raw: Any) -> dict[str, Any]:
    width, height = raw.screen_dims
    shapes: list[Shape] = [["r", 0, height - 10, width, 10, "#7a4b2a"]]  # zombies reaching the bottom end the game
    for zombie in raw.zombie_list:
        shapes.append(["c", zombie.rect.centerx, zombie.rect.centery, 22, "#4f9a3a"])
    for player in raw.agent_map.values():
        if not player.is_alive:
            continue
        for weapon in player.weapons:
            x, y = weapon.rect.center
            dx, dy = weapon.direction
            shapes.append(["l", x - 14 * dx, y - 14 * dy, x + 14 * dx, y + 14 * dy, "#222222", 3])
        x, y = player.rect.center
        dx, dy = player.direction
        shapes.append(["c", x, y, 20, "#2f5fb3" if player.agent_name.startswith("archer") else "#8a8a8a"])
        shapes.append(["l", x, y, x + 30 * dx, y + 30 * dy, "#10244d", 4])  # where it faces (and shoots)
    return {"w": width, "h": height, "bg": "#d9c7a0", "shapes": shapes}


_CELL = 64
_TERRAIN = {"X": "#b48a5a", "P": "#555555", "O": "#e8c84a", "D": "#dddddd", "S": "#7fbf7f", " ": "#f4eede"}
_TERRAIN_LABEL = {"P": "pot", "O": "onions", "D": "dishes", "S": "serve"}
_OBJECT_COLOR = {"onion": "#e0b020", "dish": "#ffffff", "soup": "#e07020", "tomato": "#d03020"}


def _overcooked_index(seat: str) -> int:
    return int(seat.rsplit("_", 1)[1])


def _overcooked_object(obj: Any, cx: float, cy: float, radius: float) -> list[Shape]:
    shapes: list[Shape] = [["c", cx, cy, radius, _OBJECT_COLOR.get(obj.name, "#999999")]]
    if obj.name == "soup":
        # onions in it, then the cooking ticks left ("ok" once ready)
        status = "ok" if obj.is_ready else (str(obj.cook_time_remaining) if obj.is_cooking else "")
        shapes.append(["t", cx, cy + 4, f"{len(obj.ingredients)} {status}".strip(), "#000000", 12])
    return shapes


def _overcooked_scene(raw: Any) -> dict[str, Any]:
    terrain = raw.mdp.terrain_mtx
    shapes: list[Shape] = []
    for y, row in enumerate(terrain):
        for x, cell in enumerate(row):
            shapes.append(["r", x * _CELL, y * _CELL, _CELL - 1, _CELL - 1, _TERRAIN.get(cell, "#cccccc")])
            if cell in _TERRAIN_LABEL:
                shapes.append(["t", (x + 0.5) * _CELL, (y + 0.85) * _CELL, _TERRAIN_LABEL[cell], "#000000", 11])
    state = raw.state_
    for (x, y), obj in state.objects.items():
        shapes += _overcooked_object(obj, (x + 0.5) * _CELL, (y + 0.45) * _CELL, _CELL * 0.22)
    for index, player in enumerate(state.players):
        x, y = player.position
        cx, cy = (x + 0.5) * _CELL, (y + 0.5) * _CELL
        dx, dy = player.orientation
        shapes.append(["c", cx, cy, _CELL * 0.32, "#2f5fb3" if index == 0 else "#b33f2f"])
        shapes.append(["l", cx, cy, cx + dx * _CELL * 0.45, cy + dy * _CELL * 0.45, "#000000", 4])
        if player.held_object is not None:
            shapes += _overcooked_object(player.held_object, cx + dx * _CELL * 0.3, cy + dy * _CELL * 0.3, _CELL * 0.15)
    return {"w": len(terrain[0]) * _CELL, "h": len(terrain) * _CELL, "bg": "#222222", "shapes": shapes}


_SCENES = {"kaz": _kaz_scene, "tag": _mpe_scene, "spread": _mpe_scene, "overcooked": _overcooked_scene}


def scene(embedded: Any) -> dict[str, Any]:
    """The scene of an embedded game's current state (see the module docstring).

    :param embedded: a :class:`wrappers.embed.PartnerEmbeddedEnv` (``SingleAIEnv(...).embedded``)
    """
    name = embedded.game.name
    if name not in _SCENES:
        raise ValueError(f"No scene for game {name!r}: expected one of {sorted(_SCENES)}")
    out = _SCENES[name](embedded.game.env.unwrapped)
    marker = seat_marker(embedded)
    out["you"] = None if marker is None else [round(v, 1) for v in marker]
    return out
