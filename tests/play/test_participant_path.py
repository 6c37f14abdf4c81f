"""A participant's path before and after the study's games: instructions, the practice game (in no analysis), the
final score of every game, the completion code and the completion URL."""

from __future__ import annotations

import csv
import io
import json

from sb3_rlhg.play import report
from sb3_rlhg.play.guide import guide
from tests.play.test_web import ADMIN, ANSWERS, join, make_client
from wrappers.partners.keyboard import KeyPartner


def test_reset_clears_the_key_press_count():
    partner = KeyPartner("tag")
    partner.press("up")
    partner.release("up")
    partner.press("left")
    assert partner.n_key_presses == 2
    partner.reset()
    assert partner.n_key_presses == 0 and partner(None, {}) == partner.idle_action


def test_every_game_has_instructions_with_a_legend_of_its_pieces():
    for game in ("tag", "kaz", "overcooked-cramped_room"):
        text = guide(game, n_agents=2, games_per_agent=3, practice_steps=100)
        for part in ("title", "what", "keys", "score", "teammate", "games"):
            assert text[part], (game, part)
        assert "6 short games" in text["games"] and "practice" in text["games"]
        assert all(color.startswith("#") and meaning for color, meaning in text["legend"])
    assert "red disc" in guide("tag", 1, 1, 0)["what"] and "practice" not in guide("tag", 1, 1, 0)["games"]


def test_the_legend_shows_the_colours_the_game_draws():
    from sb3_rlhg.play.match import load_agent, open_match
    from sb3_rlhg.play.scenes import scene
    from tests.play.conftest import KAZ_AGENT, OVERCOOKED_AGENT, TAG_AGENT

    for game, agent in (("tag", TAG_AGENT), ("kaz", KAZ_AGENT), ("overcooked-cramped_room", OVERCOOKED_AGENT)):
        policy, partner = load_agent(agent), KeyPartner(game)
        env = open_match(game, policy, partner, max_cycles=200)
        obs, _ = env.reset(seed=0)
        legend = {color for color, _ in guide(game, 1, 1, 0)["legend"]}
        drawn: set[str] = set()
        partner.press("space")  # KAZ's arrows fly once shot (the zombies come within a few dozen steps)
        for _ in range(200):
            drawn |= {shape[5] if shape[0] in "rl" else shape[4] for shape in scene(env.embedded)["shapes"]}
            obs, _, terminated, truncated, _ = env.step(policy(obs, {}))
            if legend <= drawn or terminated or truncated:
                break
        env.close()
        assert legend <= drawn, (game, legend - drawn)


def play_all(client, token: str) -> list[dict]:
    """Every game of the participant on one connection, answering the questions; returns the messages."""
    messages = []
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "hello", "token": token}))
        state = ws.receive_json()["state"]
        while state["page"] != "thanks":
            if state["page"] == "questions":
                response = client.post("/api/answers", json=ANSWERS, headers={"X-Session-Token": token})
                state = response.json()
                continue
            ws.send_text(json.dumps({"type": "start"}))
            message = ws.receive_json()
            while message["type"] != "state":
                messages.append(message)
                message = ws.receive_json()
            state = message["state"]
    return messages


def test_a_practice_game_comes_first_and_counts_in_no_analysis(tmp_path):
    client, store = make_client(tmp_path, practice_steps=5, games_per_agent=1)
    with client:
        token, state = join(client, "learner")
        assert state["page"] == "play" and state["practice"] and state["first"] and state["block"] == -1
        assert state["guide"]["legend"] and "practice" in state["guide"]["games"]
        messages = play_all(client, token)
        summary = client.get("/api/admin/summary", headers=ADMIN).json()
        rows = list(csv.DictReader(io.StringIO(client.get("/api/admin/games.csv", headers=ADMIN).text)))
    overs = [m for m in messages if m["type"] == "over"]
    # every game's final score reaches the page, the last one of each agent too
    assert [m["practice"] for m in overs] == [True, False, False] and all("score" in m for m in overs)
    assert [m["steps"] for m in overs] == [5, 12, 12]
    games = sorted(store.table("games"), key=lambda g: g["id"])
    assert [(g["block"], g["status"], g["steps"]) for g in games] == [(-1, "practice", 5), (0, "done", 12), (1, "done", 12)]
    assert games[0]["agent"] == store.participant("learner")["agent_order"][0]  # the first agent's
    assert games[0]["seed"] != games[1]["seed"]  # not the first real game's seed
    assert [a["games"] for a in summary["agents"]] == [1, 1]  # the practice game is in no agent's games
    assert summary["participants"][0]["games_unfinished"] == 0 and summary["participants"][0]["practice"] == 1
    assert [r["kind"] for r in rows] == ["practice", "study", "study"]
    assert rows[0]["helped"] == "" and rows[1]["helped"] == "4"  # the practice row carries no answers
    assert len(report.demonstrations(store).actions) == 24  # the study's two games, not the practice
    assert len(report.demonstrations(store, practice=True).actions) == 29


def test_the_thanks_page_has_a_completion_code_kept_with_the_participant_and_the_completion_url(tmp_path):
    url = "https://app.prolific.com/submissions/complete?cc={code}&p={participant}"
    client, store = make_client(tmp_path, games_per_agent=1, max_cycles=3, completion_url=url)
    with client:
        codes = []
        for pid in ("done-1", "done-2"):
            token, _ = join(client, pid)
            play_all(client, token)
            thanks = client.get("/api/state", headers={"X-Session-Token": token}).json()
            again = client.get("/api/state", headers={"X-Session-Token": token}).json()
            assert thanks["page"] == "thanks" and thanks["completion_code"] == again["completion_code"]
            assert thanks["completion_url"] == url.format(code=thanks["completion_code"], participant=pid)
            codes.append(thanks["completion_code"])
        rows = list(csv.DictReader(io.StringIO(client.get("/api/admin/games.csv", headers=ADMIN).text)))
    assert codes[0] != codes[1] and all(len(code) >= 12 for code in codes)
    assert {(r["participant"], r["completion_code"]) for r in rows} == {("done-1", codes[0]), ("done-2", codes[1])}
    assert store.settings()["completion:done-1"] == codes[0]  # kept in the database: the same after a restart


def test_the_command_line_sets_the_practice_the_completion_url_and_the_hello_timeout(monkeypatch, tmp_path):
    from sb3_rlhg.play import server_cli, web

    monkeypatch.chdir(tmp_path)  # the default --data, and its admin token file, are in the working directory

    started = []
    monkeypatch.setattr(web, "serve", lambda config, data, **_: started.append(config))
    flags = ["--practice-steps", "0", "--completion-url", "https://x/{participant}", "--hello-timeout", "3"]
    server_cli.main(["--game", "tag", *flags])
    config = started[0]
    assert (config.practice_steps, config.completion_url, config.hello_timeout) == (0, "https://x/{participant}", 3.0)
    defaults = server_cli.make_parser().parse_args([])
    assert (defaults.practice_steps, defaults.completion_url, defaults.hello_timeout) == (100, None, 10.0)
