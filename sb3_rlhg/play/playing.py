"""A participant's game on the server: its clock, its frames, its steps in the database, and its actual rate.

The event loop keeps each game's clock (``rate`` steps per second; a game that falls behind goes on at the rate,
it does not burst to catch up) and computes the human's action from the page's keys; the runner
(:mod:`sb3_rlhg.play.runner`) steps the env and the agent. Each game records the rate it actually ran at
(``games.actual_rate``: steps per second between its first and its last step) beside the rate it was set to
(``games.rate``), and the server logs a warning when a game runs more than :data:`SLOW` below it: once during the
game (after :data:`WARN_AFTER` seconds of steps), and at its end.
"""

from __future__ import annotations

import asyncio
import json
import logging
from typing import TYPE_CHECKING, Any

import numpy as np

from sb3_rlhg.play import protocol
from sb3_rlhg.play.store import DONE, INTERRUPTED, LEFT, PRACTICE

if TYPE_CHECKING:
    from fastapi import WebSocket

    from sb3_rlhg.play.web import StudyServer
    from wrappers.partners.keyboard import KeyPartner

log = logging.getLogger("sb3_rlhg.play")

#: a game more than this fraction below its set rate is slow (warned about, counted on the admin page)
SLOW = 0.10
#: seconds of steps before a game's rate so far is checked
WARN_AFTER = 2.0


def actual_rate(steps: int, first_wall: float | None, last_wall: float | None) -> float | None:
    """Steps per second between the first and the last of ``steps`` steps (None below two steps)."""
    if steps < 2 or first_wall is None or last_wall is None or last_wall <= first_wall:
        return None
    return (steps - 1) / (last_wall - first_wall)


def is_slow(actual: float | None, rate: float | None) -> bool:
    """Whether a game ran more than :data:`SLOW` below its set rate (unknown rates are not slow)."""
    return actual is not None and rate is not None and actual < (1.0 - SLOW) * rate


def warn_slow(game_id: int, pid: str, actual: float, rate: float, steps: int, during: bool) -> None:
    when = f"after {steps} steps" if during else f"over its {steps} steps"
    log.warning(
        "game %d (participant %s) runs at %.2f steps/s %s, %.0f %% below its set %.2f: the server is overloaded",
        game_id, pid, actual, when, 100 * (1 - actual / rate), rate,
    )  # fmt: skip


async def play_game(server: StudyServer, ws: WebSocket, participant: dict[str, Any], partner: KeyPartner) -> None:
    """Play the participant's next game to its end (or until the page leaves), recording every step."""
    config, store, pid = server.config, server.store, participant["pid"]
    done, answered = await server.run_db(store.progress, pid)
    page = server.next_page(participant, done, answered)
    if page["page"] != "play":
        await ws.send_json({"type": "state", "state": await server.state(participant)})
        return
    agent_index, block, round_ = page["agent"], page["block"], page["round"]
    seed = protocol.game_seed(server.salt, participant["number"], -1 if page["practice"] else round_)
    practice = page["practice"]
    max_cycles = config.practice_steps if practice else config.max_cycles
    handle, opening = await server.runner.open(agent_index, max_cycles, seed)
    loop = asyncio.get_running_loop()
    writes: list[asyncio.Future] = []
    human, task, t = np.zeros(opening["n_goals"]), 0.0, 0
    game_id: int | None = None
    status, rate, warned = LEFT, config.rate, False
    first_wall = last_wall = None
    batch: list[dict[str, Any]] = []
    try:
        game_id = await server.run_db(store.start_game, pid, agent_index, block, round_, seed, opening["seat"], rate)
        code = server.agents[agent_index]["code"]
        header = {"code": code, "block": block, "round": round_, "max_steps": opening["max_steps"], "rate": rate}
        header["practice"] = practice
        await ws.send_json({"type": "ready", **header, "countdown": config.countdown, "scene": opening["scene"]})
        await asyncio.sleep(config.countdown)
        partner.reset()  # the partner lives for the connection: its key-press count starts again at each game
        started = loop.time()
        next_tick, last_flush = started, started
        ended = False
        while not ended:
            out = await server.runner.step(handle, partner(None, {}))
            row = out["row"]
            human += out["human_reward"]
            task += row["reward"]
            last_wall = round(loop.time() - started, 4)
            first_wall = last_wall if first_wall is None else first_wall
            batch.append({"game_id": game_id, "t": t, "wall": last_wall, **row})
            t += 1
            ended = row["terminated"] or row["truncated"]
            frame = {"type": "frame", "t": t, "score": float(human.sum()), "team": float(task), "scene": out["scene"]}
            await ws.send_json(frame)
            now = loop.time()
            if now - last_flush >= config.flush_seconds and not ended:
                writes.append(loop.run_in_executor(server.db, store.add_steps, batch))
                batch, last_flush = [], now
                so_far = actual_rate(t, first_wall, last_wall)
                if not warned and t >= WARN_AFTER * rate and is_slow(so_far, rate):
                    warn_slow(game_id, pid, so_far, rate, t, during=True)
                    warned = True
            next_tick += 1.0 / rate
            delay = next_tick - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
            else:
                next_tick = loop.time()  # fell behind: go on at the rate, do not burst to catch up
        status = PRACTICE if practice else DONE
    finally:
        if game_id is not None:
            if status == LEFT and server.stopping:
                status = INTERRUPTED  # the server stopped, not the page: played again, as after a crash
            actual = actual_rate(t, first_wall, last_wall)
            summary = {
                "game_id": game_id,
                "status": status,
                "steps": t,
                "human_return": float(human.sum()),
                "human_returns": json.dumps([float(x) for x in human]),
                "task_return": float(task),
                "key_presses": partner.n_key_presses,
                "actual_rate": actual,
            }
            writes.append(loop.run_in_executor(server.db, store.add_steps, batch, summary))
            if is_slow(actual, rate):
                warn_slow(game_id, pid, actual, rate, t, during=False)
        try:
            server.runner.close(handle)  # after the summary is queued: nothing here may keep it from the database
        finally:
            await asyncio.gather(*writes)
    await ws.send_json({"type": "over", "score": float(human.sum()), "team": float(task), "steps": t, "practice": practice})
    await ws.send_json({"type": "state", "state": await server.state(await server.run_db(store.participant, pid))})
