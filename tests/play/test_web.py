"""The browser kit's app, in process (Starlette's TestClient): the protocol, what is recorded, validation, isolation."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from sb3_rlhg.demos.recording import load_demonstrations
from sb3_rlhg.play import protocol, report, web
from sb3_rlhg.play.session import QUESTIONS
from sb3_rlhg.play.store import ITEMS, Store
from sb3_rlhg.play.web import StudyConfig, create_app
from tests.play.conftest import KAZ_AGENT, OVERCOOKED_AGENT, TAG_AGENT
from wrappers.partners.keyboard import KEY_MAPS, OVERCOOKED_INTERACT
from wrappers.partners.scripted import MPE_LEFT, MPE_NOOP, MPE_RIGHT, MPE_UP

ADMIN = {"Authorization": "Bearer adm"}
ANSWERS = {"helped": 4, "enjoyed": 3, "expected": 2, "again": 5, "comment": "fine"}


def make_client(tmp_path: Path, **kwargs) -> tuple[TestClient, Store]:
    settings = {
        "game": "tag",
        "agents": [TAG_AGENT, TAG_AGENT],
        "labels": ["A", "B"],
        "games_per_agent": 2,
        "rate": 500.0,
        "max_cycles": 12,
        "countdown": 0.0,
        "admin_token": "adm",
        "practice_steps": 0,  # the practice game has tests of its own (test_participant_path.py)
        "inline_games": 0,  # every game in a worker thread (the first game on the event loop: test_rates.py)
        **kwargs,
    }
    store = Store(f"sqlite:///{tmp_path / 'study.sqlite'}")
    return TestClient(create_app(StudyConfig(**settings), store)), store


def join(client: TestClient, pid: str, consent: bool = True) -> tuple[str, dict]:
    response = client.post("/api/join", json={"participant": pid})
    assert response.status_code == 200, response.text
    token = response.json()["token"]
    state = response.json()["state"]
    if consent:
        state = client.post("/api/consent", headers={"X-Session-Token": token}).json()
    return token, state


def start_game(ws: Any, token: str) -> None:
    """Say hello on an open websocket and start the participant's next game (its first message is next)."""
    ws.send_text(json.dumps({"type": "hello", "token": token}))
    ws.receive_json()
    ws.send_text(json.dumps({"type": "start"}))


def play_game(client: TestClient, token: str, keys: dict[int, tuple[str, bool]] | None = None) -> list[dict]:
    """Play one game over the websocket; returns the messages from ``ready`` to the next ``state``."""
    keys = keys or {}
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "hello", "token": token}))
        assert ws.receive_json()["state"]["page"] == "play"
        ws.send_text(json.dumps({"type": "start"}))
        messages = [ws.receive_json()]
        while messages[-1]["type"] != "state":
            if messages[-1]["type"] == "frame" and messages[-1]["t"] in keys:
                key, down = keys[messages[-1]["t"]]
                ws.send_text(json.dumps({"type": "key", "key": key, "down": down}))
            messages.append(ws.receive_json())
    return messages


def test_balanced_latin_square_counterbalances_first_places_and_successions():
    for n in (2, 3, 4, 5):
        rows = protocol.balanced_latin_square(n)
        assert len(rows) == (n if n % 2 == 0 else 2 * n)
        assert all(sorted(row) == list(range(n)) for row in rows)
        for place in range(n):  # every agent equally often in every place
            counts = np.bincount([row[place] for row in rows], minlength=n)
            assert len(set(counts)) == 1
        pairs = [(row[i], row[i + 1]) for row in rows for i in range(n - 1)]
        counts = {(a, b): pairs.count((a, b)) for a in range(n) for b in range(n) if a != b}
        assert len(set(counts.values())) == 1, counts  # every agent follows every other equally often
    assert [protocol.agent_order(k, 2) for k in range(4)] == [[0, 1], [1, 0], [0, 1], [1, 0]]
    with pytest.raises(ValueError, match="at least one agent"):
        protocol.balanced_latin_square(0)


def test_the_answer_form_asks_the_questionnaire_of_play_py():
    assert tuple(QUESTIONS) == ITEMS == tuple(f for f in protocol.Answers.model_fields if f != "comment")


def test_a_participant_goes_through_the_protocol_and_every_step_is_recorded(tmp_path):
    client, store = make_client(tmp_path, rate=40.0)
    with client:
        token, state = join(client, "p-1")
        assert state["page"] == "play" and state["round"] == 0
        codes = []
        for block in range(2):
            for round_ in range(2):
                messages = play_game(client, token, keys={3: ("up", True), 6: ("up", False), 8: ("left", True)})
                ready, frames, over, after = messages[0], messages[1:-2], messages[-2], messages[-1]["state"]
                assert ready["type"] == "ready" and (ready["block"], ready["round"]) == (block, round_)
                assert [f["t"] for f in frames] == list(range(1, 13)) and over == {**over, "type": "over", "steps": 12}
                assert ready["scene"]["you"] is not None and ready["scene"]["shapes"]
                codes.append(ready["code"])
            assert after["page"] == "questions" and after["questions"] == QUESTIONS
            headers = {"X-Session-Token": token}
            state = client.post("/api/answers", headers=headers, json=ANSWERS).json()
        assert state["page"] == "thanks"
        assert len(set(codes)) == 2 and all(c in {a["code"] for a in client.app.state.server.agents} for c in codes)
        assert "label" not in json.dumps(state) and "A" not in codes  # blind: codes only
    counts = store.counts()
    assert (counts["games"], counts["steps"], counts["answers"]) == (4, 48, 2)
    steps = store.game_steps([1])
    assert [s["t"] for s in steps] == list(range(12))
    # the keys reach the game within a step or two of the frame they answer: compare the runs of actions
    runs = [a for i, a in enumerate(s["human_action"] for s in steps) if i == 0 or a != steps[i - 1]["human_action"]]
    assert runs in ([MPE_NOOP, MPE_UP, MPE_NOOP, MPE_LEFT], [MPE_NOOP, MPE_UP, MPE_LEFT]), runs
    assert len(np.frombuffer(steps[0]["ai_obs"], np.float32)) == client.app.state.server.policies[0].observation_space.shape[0]
    games = store.table("games")
    assert {g["status"] for g in games} == {"done"} and [g["seed"] for g in games[:2]] != [None, None]
    # the same seeds with each agent: a paired design
    assert sorted(g["seed"] for g in games if g["block"] == 0) == sorted(g["seed"] for g in games if g["block"] == 1)


def test_participants_resume_where_they_stopped_and_a_game_left_midway_is_played_again(tmp_path):
    client, store = make_client(tmp_path, max_cycles=400, rate=100.0)
    with client:
        token, _ = join(client, "p-2")
        with client.websocket_connect("/ws") as ws:
            start_game(ws, token)
            for _ in range(6):
                ws.receive_json()
        # the page closed mid-game: the game is kept as 'left' with its steps, and not counted
        again, state = join(client, "p-2", consent=False)
        assert again != token and (state["page"], state["block"], state["round"]) == ("play", 0, 0)
        deadline = time.monotonic() + 10  # the server finishes the game (writes its last steps) once it sees the close
        while store.table("games")[0]["status"] == "playing" and time.monotonic() < deadline:
            time.sleep(0.05)
        games = store.table("games")
        assert [g["status"] for g in games] == ["left"] and 0 < games[0]["steps"] == store.counts()["steps"]


def test_stopping_the_games_before_their_pages_leave_ends_them_interrupted_with_every_step(tmp_path):
    # the order in which a stopping uvicorn ends the websockets and the lifespan is not fixed: a game its handler has
    # not ended yet is stopped by the lifespan (StudyServer.stop_games) and still writes its summary and steps
    client, store = make_client(tmp_path, max_cycles=4000, rate=100.0)
    server: web.StudyServer = client.app.state.server
    with client:
        token, _ = join(client, "p-stop")
        with client.websocket_connect("/ws") as ws:
            start_game(ws, token)
            while ws.receive_json().get("t", 0) < 10:
                pass
            ws.portal.call(server.stop_games)  # on the game's own event loop, while its page is still open
            games = store.table("games")
            assert [g["status"] for g in games] == ["interrupted"], games
            assert 10 <= games[0]["steps"] == store.counts()["steps"]
            assert all(game.done() for game in server.playing.values())


def test_sessions_are_private_and_the_admin_routes_need_the_token(tmp_path):
    client, store = make_client(tmp_path, games_per_agent=1)
    with client:
        one, _ = join(client, "alice")
        two, _ = join(client, "bob")
        play_game(client, one)
        assert client.post("/api/answers", headers={"X-Session-Token": two}, json=ANSWERS).status_code == 409
        assert client.get("/api/state", headers={"X-Session-Token": two}).json()["round"] == 0  # bob's own state
        assert client.get("/api/state").status_code == 401
        assert client.get("/api/state", headers={"X-Session-Token": "not-a-token"}).status_code == 401
        for path in ("/api/admin/summary", "/api/admin/games.csv", "/api/admin/plot.png"):
            assert client.get(path).status_code == 401
            assert client.get(path, headers={"Authorization": "Bearer wrong"}).status_code == 401
            assert client.get(path, headers=ADMIN).status_code == 200
        # the order of agents is counterbalanced: the second participant starts with the other agent
        orders = [p["order"] for p in client.get("/api/admin/summary", headers=ADMIN).json()["participants"]]
        assert orders[0] == orders[1][::-1]


@pytest.mark.parametrize(
    ("message", "code"),
    [
        (json.dumps({"type": "teleport"}), 1007),
        ("{not json", 1007),
        (json.dumps({"type": "key", "key": "up", "down": True, "extra": 1}), 1007),
        (json.dumps({"type": "key", "key": "up", "down": "yes"}), 1007),
        (json.dumps({"type": "key", "key": "f13", "down": True}), 1007),  # no game's key
        (json.dumps({"type": "hello", "token": "x" * 40}), 1008),
        ("x" * 600, 1009),
        (b"\x00\x01", 1003),
    ],
)
def test_invalid_messages_close_the_connection_and_the_server_goes_on(tmp_path, message, code):
    client, store = make_client(tmp_path)
    with client:
        token, _ = join(client, "p-3")
        with client.websocket_connect("/ws") as ws:
            ws.send_text(json.dumps({"type": "hello", "token": token}))
            ws.receive_json()
            ws.send_bytes(message) if isinstance(message, bytes) else ws.send_text(message)
            with pytest.raises(WebSocketDisconnect) as closed:
                ws.receive_json()
            assert closed.value.code == code
        assert len(play_game(client, token)) > 3  # the next connection plays


def test_the_first_message_must_name_a_valid_session(tmp_path):
    client, _ = make_client(tmp_path)
    with client:
        for first in ({"type": "start"}, {"type": "hello", "token": "unknown-token"}):
            with client.websocket_connect("/ws") as ws:
                ws.send_text(json.dumps(first))
                with pytest.raises(WebSocketDisconnect) as closed:
                    ws.receive_json()
                assert closed.value.code == 1008


def test_bad_ids_answers_and_lists_are_refused_with_the_reason(tmp_path):
    client, _ = make_client(tmp_path, participants={"P-ok"})
    with client:
        assert client.post("/api/join", json={"participant": "not allowed"}).status_code == 422
        refused = client.post("/api/join", json={"participant": "P-other"})
        assert refused.status_code == 403 and "P-other" in refused.json()["detail"]
        token, _ = join(client, "P-ok")
        play_game(client, token)
        play_game(client, token)
        bad = client.post("/api/answers", headers={"X-Session-Token": token}, json={**ANSWERS, "helped": 6})
        assert bad.status_code == 422


def test_a_restart_with_other_agents_is_refused(tmp_path):
    make_client(tmp_path)[0].close()
    with pytest.raises(ValueError, match="holds another study"):
        make_client(tmp_path, labels=["A", "C"])


def test_kaz_and_overcooked_are_played_with_their_own_keys(tmp_path):
    kaz, _ = make_client(tmp_path / "kaz", game="kaz", agents=[KAZ_AGENT], labels=["K"], max_cycles=15)
    with kaz:
        token, _ = join(kaz, "k-1")
        messages = play_game(kaz, token, keys={2: ("space", True), 3: ("space", False)})
        assert messages[0]["scene"]["w"] == 1280 and messages[-2]["steps"] == 15
    overcooked, store = make_client(
        tmp_path / "oc", game="overcooked-cramped_room", agents=[OVERCOOKED_AGENT], labels=["O"], max_cycles=10
    )
    with overcooked:
        token, _ = join(overcooked, "o-1")
        messages = play_game(overcooked, token, keys={1: ("space", True)})
        assert messages[0]["scene"]["you"] is not None and messages[-2]["steps"] == 10
    assert OVERCOOKED_INTERACT in [s["human_action"] for s in store.game_steps([1])]


def test_the_database_exports_demonstrations_for_cloning_and_a_csv(tmp_path):
    client, store = make_client(tmp_path, games_per_agent=1, rate=40.0)
    with client:
        for pid in ("e-1", "e-2"):
            token, _ = join(client, pid)
            play_game(client, token, keys={2: ("right", True)})
            client.post("/api/answers", headers={"X-Session-Token": token}, json=ANSWERS)
    summary = report.export(store, demos=tmp_path / "demos.npz", csv_path=tmp_path / "games.csv")
    demos = load_demonstrations(tmp_path / "demos.npz", game="tag", seat="adversary_0")
    assert demos.n_steps == 24 and demos.n_episodes == 2
    assert [s["source"] for s in demos.metadata["sessions"]] == ["web:e-1", "web:e-2"]
    first_game = demos.actions[:12]
    assert first_game[0] == MPE_NOOP and first_game[-1] == MPE_RIGHT  # RIGHT held from about step 2 to the end
    lines = (tmp_path / "games.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[0].startswith("game_id,participant,agent,label")
    first = summary["agents"][0]
    assert first["games"] == 1 and first["helped"]["mean"] == 4 and first["comments"] == ["fine"]


def test_summarize_sessions_reads_the_database_and_writes_the_exports(tmp_path, capsys):
    from sb3_rlhg.play.sessions import main

    client, store = make_client(tmp_path, games_per_agent=1, rate=100.0)
    with client:
        token, _ = join(client, "s-1")
        play_game(client, token)
        client.post("/api/answers", headers={"X-Session-Token": token}, json=ANSWERS)
    store.close()
    rows = main(["--db", str(tmp_path / "study.sqlite"), "--csv", str(tmp_path / "g.csv"), "--demos", str(tmp_path / "d.npz")])
    printed = capsys.readouterr().out
    assert [r["label"] for r in rows] == ["A", "B"] and rows[0]["games"] == 1 and rows[1]["games"] == 0
    assert "human return" in printed and "steps 12" in printed and "rates: 1 games at a median" in printed
    assert load_demonstrations(tmp_path / "d.npz").n_steps == 12 and (tmp_path / "g.csv").is_file()
    with pytest.raises(SystemExit, match="does not exist"):
        main(["--db", str(tmp_path / "missing.sqlite")])


def test_one_participant_cannot_play_in_two_windows_at_once(tmp_path):
    client, _ = make_client(tmp_path, max_cycles=300, rate=50.0)
    with client:
        token, _ = join(client, "twice")
        with client.websocket_connect("/ws") as first, client.websocket_connect("/ws") as second:
            for ws in (first, second):
                ws.send_text(json.dumps({"type": "hello", "token": token}))
                ws.receive_json()
            first.send_text(json.dumps({"type": "start"}))
            assert first.receive_json()["type"] == "ready"
            second.send_text(json.dumps({"type": "start"}))
            with pytest.raises(WebSocketDisconnect) as closed:
                second.receive_json()
            assert closed.value.code == 1008
            assert first.receive_json()["type"] == "frame"


def test_a_recurrent_agent_plays_with_its_lstm_state_carried_through_the_game(tmp_path, monkeypatch):
    import gymnasium as gym
    import torch as th
    from sb3_contrib import RecurrentPPO

    import wrappers  # noqa: F401  (registers the ids)

    model = RecurrentPPO("MlpLstmPolicy", gym.make("rlhg/Tag-v0"), policy_kwargs={"lstm_hidden_size": 8}, seed=0)
    with th.no_grad():  # large weights, so the state changes the actions
        for parameter in model.policy.parameters():
            parameter.mul_(4.0)
    model.save(tmp_path / "lstm.zip")
    # fixed game seeds (the study's salt is random): in some games the argmax actions happen not to depend on the state
    monkeypatch.setattr(web.secrets, "token_hex", lambda n: "5a" * n)
    client, store = make_client(tmp_path, agents=[tmp_path / "lstm.zip"], labels=["lstm"], games_per_agent=2)
    with client:
        token, _ = join(client, "p-1")
        for _ in range(2):
            play_game(client, token)
    stateless = []
    for game_id in (1, 2):  # each game's actions are RecurrentPPO's own, its state carried from the game's start
        steps = store.game_steps([game_id])
        state, start, expected = None, np.ones(1, dtype=bool), []
        for step in steps:
            obs = np.frombuffer(step["ai_obs"], np.float32)
            action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
            expected.append(int(action))
            stateless.append(int(model.predict(obs, episode_start=np.ones(1, dtype=bool), deterministic=True)[0]))
            start = np.zeros(1, dtype=bool)
        assert [s["ai_action"] for s in steps] == expected and len(expected) == 12
    assert stateless != [s["ai_action"] for s in store.game_steps([1, 2])]  # the state mattered


def test_each_game_stores_its_own_key_presses(tmp_path):
    client, store = make_client(tmp_path, rate=40.0)
    with client:
        token, _ = join(client, "presses")
        with client.websocket_connect("/ws") as ws:  # both games on one connection: one key partner
            ws.send_text(json.dumps({"type": "hello", "token": token}))
            assert ws.receive_json()["state"]["page"] == "play"
            for _ in range(2):
                ws.send_text(json.dumps({"type": "start"}))
                message = ws.receive_json()
                while message["type"] != "state":
                    if message["type"] == "frame" and message["t"] in (1, 2, 3):
                        ws.send_text(json.dumps({"type": "key", "key": "up", "down": True}))
                        ws.send_text(json.dumps({"type": "key", "key": "up", "down": False}))
                    message = ws.receive_json()
    assert [g["key_presses"] for g in store.table("games")] == [3, 3]


def test_a_key_of_another_game_is_ignored_and_the_game_completes(tmp_path):
    client, store = make_client(tmp_path, rate=40.0)
    with client:
        token, state = join(client, "spacebar")
        assert sorted(state["key_names"]) == sorted(KEY_MAPS["tag"][0])  # the page sends only these
        with client.websocket_connect("/ws") as ws:
            ws.send_text(json.dumps({"type": "hello", "token": token}))
            assert ws.receive_json()["state"]["page"] == "play"
            for game in range(2):
                ws.send_text(json.dumps({"type": "start"}))
                message = ws.receive_json()
                while message["type"] != "state":
                    if game == 0 and message["type"] == "frame" and message["t"] == 2:
                        ws.send_text(json.dumps({"type": "key", "key": "space", "down": True}))  # KAZ's, not Tag's
                        ws.send_text(json.dumps({"type": "key", "key": "space", "down": False}))
                    message = ws.receive_json()
                assert message["state"]["page"] == ("play", "questions")[game]
    games = store.table("games")
    assert [(g["status"], g["round"], g["steps"]) for g in games] == [("done", 0, 12), ("done", 1, 12)]


def test_the_latin_square_rows_go_to_participants_who_consent_in_the_order_they_consent(tmp_path):
    client, store = make_client(tmp_path, agents=[TAG_AGENT] * 3, labels=["A", "B", "C"])
    rows = protocol.balanced_latin_square(3)
    with client:
        tokens = [join(client, pid, consent=False)[0] for pid in ("drop-1", "drop-2", "stays")]
        state = client.post("/api/consent", headers={"X-Session-Token": tokens[2]}).json()
        assert state["page"] == "play"
        orders = {p["pid"]: json.loads(p["agent_order"]) for p in store.table("participants")}
        assert orders["stays"] == rows[0]  # the two who never consented used up no row
        client.post("/api/consent", headers={"X-Session-Token": tokens[0]})
        client.post("/api/consent", headers={"X-Session-Token": tokens[2]})  # again: keeps its row
        orders = {p["pid"]: json.loads(p["agent_order"]) for p in store.table("participants")}
        assert (orders["stays"], orders["drop-1"]) == (rows[0], rows[1])
        summary = client.get("/api/admin/summary", headers=ADMIN).json()["participants"]
        codes = [a["code"] for a in client.app.state.server.agents]
        assert [p["order"] for p in summary] == [[codes[a] for a in rows[1]], [], [codes[a] for a in rows[0]]]


def test_a_missing_agent_zip_names_the_committed_agents_and_play_web_defaults_to_the_games_own(tmp_path, monkeypatch):
    from sb3_rlhg.play import server_cli
    from sb3_rlhg.play.session import parse_agents

    monkeypatch.chdir(TAG_AGENT.parents[2])  # the README's commands run from the checkout
    with pytest.raises(SystemExit) as error:
        parse_agents(["ppo=runs/missing-ppo.zip"], game="tag")
    message = str(error.value)
    assert "runs/missing-ppo.zip does not exist" in message
    assert "zoo_configs/pretrained/rlhg-Tag-v0.zip" in message and "KAZ" not in message  # this game's, usable as given
    started = {}
    monkeypatch.setattr("sb3_rlhg.play.web.serve", lambda config, data, **_: started.update(config=config))
    server_cli.main(["--game", "kaz", "--data", str(tmp_path / "s.sqlite")])
    assert [p.resolve() for p in started["config"].agents] == [KAZ_AGENT]


def test_an_empty_or_invalid_id_and_a_bad_answer_are_refused_in_plain_words(tmp_path):
    client, _ = make_client(tmp_path, games_per_agent=1)
    with client:
        for pid in ("", "   ", "not allowed", "x" * 65, "é"):
            refused = client.post("/api/join", json={"participant": pid})
            detail = refused.json()["detail"]
            assert refused.status_code == 422 and isinstance(detail, str) and "participant id" in detail, detail
            assert "{" not in detail and "pattern" not in detail, detail
        token, _ = join(client, "plain")
        play_game(client, token)
        bad = client.post("/api/answers", headers={"X-Session-Token": token}, json={**ANSWERS, "helped": 6})
        assert bad.status_code == 422 and isinstance(bad.json()["detail"], str) and "helped" in bad.json()["detail"]


def test_free_text_that_a_spreadsheet_would_run_goes_into_the_csv_escaped(tmp_path):
    import csv
    import io

    client, store = make_client(tmp_path, games_per_agent=1, labels=["=A", "B"])
    comments = {"f-1": '=HYPERLINK("http://x")', "f-2": "+1", "f-3": "-2+3", "f-4": "@SUM(A1)", "f-5": "fine = good"}
    with client:
        for pid, comment in comments.items():
            token, _ = join(client, pid)
            play_game(client, token)
            client.post("/api/answers", headers={"X-Session-Token": token}, json={**ANSWERS, "comment": comment})
        served = client.get("/api/admin/games.csv", headers=ADMIN).text
    report.export(store, csv_path=tmp_path / "games.csv")
    for text in (served, (tmp_path / "games.csv").read_text()):
        rows = list(csv.DictReader(io.StringIO(text)))
        assert {r["participant"]: r["comment"] for r in rows} == {
            "f-1": '\'=HYPERLINK("http://x")',
            "f-2": "'+1",
            "f-3": "'-2+3",
            "f-4": "'@SUM(A1)",
            "f-5": "fine = good",
        }
        assert {r["label"] for r in rows} <= {"'=A", "B"} and all(not r["human_return"].startswith("'") for r in rows)
    assert store.table("answers")[0]["comment"] == comments["f-1"]  # the database keeps what was written


def test_a_connection_that_sends_no_hello_is_closed_after_the_timeout(tmp_path):
    client, _ = make_client(tmp_path, hello_timeout=0.3)
    with client:
        with client.websocket_connect("/ws") as ws:  # opened, then silent (a stuck page, or a client holding sockets)
            with pytest.raises(WebSocketDisconnect) as closed:
                ws.receive_json()
            assert closed.value.code == 1008 and "hello" in closed.value.reason
        token, _ = join(client, "after-silence")
        assert len(play_game(client, token)) > 3  # a page that says hello in time plays
