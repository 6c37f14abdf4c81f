"""The study server as a process: many participants at once, and a kill in the middle of a game."""

from __future__ import annotations

import asyncio
import json
import sqlite3
import time

import pytest
import websockets.sync.client as ws_client

from sb3_rlhg.play.load import run_load
from tests.play.conftest import TAG_AGENT

RATE = 15.0


def test_eight_participants_play_at_once_and_every_step_is_saved(start_server, tmp_path):
    """Correctness under load: every game completes and every step seen is in the database. The games' rates are
    printed, not asserted: an absolute rate fails on a loaded machine (a benchmark's job, not the suite's)."""
    steps = 300  # 20 s at 15 steps/s
    server = start_server(
        ["--game", "tag", "--agent", f"a={TAG_AGENT}", "--agent", f"b={TAG_AGENT}"]
        + ["--max-cycles", str(steps), "--countdown", "0", "--practice-steps", "0", "--games-per-agent", "1"]
    )
    # a participant stops at the first page after its time is up: one game each
    reports = asyncio.run(run_load(server.url, 8, 1.0, ["up", "down", "left", "right"]))
    errors = [e for r in reports for e in r.errors]
    assert not errors, errors
    games = [g for r in reports for g in r.games]
    assert len(games) == 8 and all(g.over for g in games), [(g.participant, g.frames, g.over) for g in games]
    with sqlite3.connect(tmp_path / "study.sqlite") as db:
        recorded = db.execute(
            "SELECT g.pid, g.steps, g.status, COUNT(s.t), MAX(s.wall), MAX(s.t), MIN(s.wall), g.actual_rate, g.rate "
            "FROM games g JOIN steps s ON s.game_id = g.id GROUP BY g.id"
        ).fetchall()
    assert len(recorded) == 8
    by_participant = {g.participant: g.frames for g in games}
    for pid, game_steps, status, rows, last_wall, last_t, first_wall, actual, rate in recorded:
        # nothing lost: every step the participant saw is in the database, once, numbered without gaps
        assert status == "done" and game_steps == rows == by_participant[pid] == steps and last_t == steps - 1, (pid, rows)
        # each game's recorded rate: its set one, and the one its steps' times give
        assert rate == RATE and actual == pytest.approx((rows - 1) / (last_wall - first_wall), rel=1e-3), (pid, actual)
    seen_rates = {g.participant: round(g.rate, 2) for g in games}
    server_rates = {row[0]: round(row[7], 2) for row in recorded}
    print(f"set {RATE} steps/s; seen by the participants: {seen_rates}; the server's own step times: {server_rates}")


def test_a_killed_server_loses_at_most_the_last_second_and_restarts_cleanly(start_server, tmp_path):
    args = ["--game", "tag", "--agent", f"a={TAG_AGENT}", "--max-cycles", "600", "--countdown", "0"]
    args += ["--practice-steps", "0", "--games-per-agent", "1"]
    server = start_server(args)
    token = server.join("crash-1")
    frames = 0
    with ws_client.connect(server.ws_url()) as ws:
        ws.send(json.dumps({"type": "hello", "token": token}))
        assert json.loads(ws.recv())["state"]["page"] == "play"
        ws.send(json.dumps({"type": "start"}))
        started = time.monotonic()
        while time.monotonic() - started < 4.0:
            message = json.loads(ws.recv())
            if message["type"] == "frame":
                frames = message["t"]
                if frames == 20:
                    ws.send(json.dumps({"type": "key", "key": "left", "down": True}))
        server.kill()  # mid-game, no shutdown handler
    db_path = tmp_path / "study.sqlite"
    with sqlite3.connect(db_path) as db:
        recorded = db.execute("SELECT COUNT(*) FROM steps").fetchone()[0]
        status = db.execute("SELECT status FROM games").fetchall()
    assert status == [("playing",)]
    assert frames >= 50 and recorded >= frames - RATE, (frames, recorded)  # at most the last second is lost
    assert recorded <= frames
    # restart on the same database: the game is marked interrupted, its steps stay, the participant plays it again
    again = start_server(args, data=db_path)
    with sqlite3.connect(db_path) as db:
        assert db.execute("SELECT status, steps FROM games").fetchall() == [("interrupted", recorded)]
    assert "1 game(s) interrupted" in again.read_log()
    token = again.join("crash-1", consent=False)
    with ws_client.connect(again.ws_url()) as ws:
        ws.send(json.dumps({"type": "hello", "token": token}))
        state = json.loads(ws.recv())["state"]
        assert (state["page"], state["round"]) == ("play", 0)
        ws.send(json.dumps({"type": "start"}))
        assert json.loads(ws.recv())["type"] == "ready"
        assert json.loads(ws.recv())["type"] == "frame"


def test_a_stopped_server_marks_the_game_being_played_interrupted_with_its_steps(start_server, tmp_path):
    args = ["--game", "tag", "--agent", f"a={TAG_AGENT}", "--max-cycles", "600", "--countdown", "0"]
    args += ["--practice-steps", "0", "--games-per-agent", "1"]
    server = start_server(args)
    token = server.join("stop-1")
    with ws_client.connect(server.ws_url()) as ws:
        ws.send(json.dumps({"type": "hello", "token": token}))
        assert json.loads(ws.recv())["state"]["page"] == "play"
        ws.send(json.dumps({"type": "start"}))
        frames = 0
        while frames < 20:
            message = json.loads(ws.recv())
            frames = message.get("t", frames)
        server.process.terminate()  # SIGTERM: a graceful stop (Ctrl-C is the same)
        server.process.wait(20)  # uvicorn stops gracefully, then re-raises the signal: the exit code is -15
    with sqlite3.connect(tmp_path / "study.sqlite") as db:
        ((status, steps, recorded),) = db.execute("SELECT status, steps, (SELECT COUNT(*) FROM steps) FROM games").fetchall()
    assert status == "interrupted" and steps == recorded >= 20, (
        status,
        steps,
        recorded,
        server.process.returncode,
        server.read_log(),
    )
