"""The browser play kit: participants play the human's seat in their browser, beside agents shown only by a code.

``scripts/play_web.py --game tag --agent A.zip --agent B.zip --data study.sqlite`` starts it (FastAPI on
uvicorn). Each participant's game runs on the server at a fixed rate (:data:`sb3_rlhg.play.match.PLAY_RATES`);
every step the page gets the game's scene (:mod:`sb3_rlhg.play.scenes`) and sends the keys it sees. The event loop
keeps the games' clocks (:mod:`sb3_rlhg.play.playing`); the games are stepped in worker threads or processes
(:mod:`sb3_rlhg.play.runner`), and each records the rate it actually ran at (a warning in the log if it is more
than 10 % slow). The
protocol (:mod:`sb3_rlhg.play.protocol`): id, consent, the instructions (:mod:`sb3_rlhg.play.guide`), a practice
game (status ``practice``, in no analysis), the agents in a Latin-square order, N games each, the four questions
after each agent, thanks with a completion code (and a link to ``completion_url``). Everything goes to the
database (:mod:`sb3_rlhg.play.store`): each game's steps in a transaction every ``flush_seconds``, each answer in
its own.

Routes: ``/`` the participant's page; ``POST /api/join``, ``GET /api/state``, ``POST /api/consent``,
``POST /api/answers`` (the participant's own session, header ``X-Session-Token``); ``/ws`` the game
(first message ``hello`` with the token, within ``hello_timeout`` s); ``/admin`` the admin page and ``/api/admin/*`` its data
(header ``Authorization: Bearer <admin token>``; :mod:`sb3_rlhg.play.admin`), among them
``DELETE /api/admin/participants/{pid}``, the withdrawal of a participant and their data.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import secrets
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any
from urllib.parse import quote

import anyio
from fastapi import Depends, FastAPI, Header, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import ValidationError

from sb3_rlhg.play import protocol, report
from sb3_rlhg.play.admin import add_withdraw_route, require_admin
from sb3_rlhg.play.guide import guide
from sb3_rlhg.play.match import load_agent, open_match
from sb3_rlhg.play.playing import play_game
from sb3_rlhg.play.runner import make_runner
from sb3_rlhg.play.session import _CODE_ALPHABET, QUESTIONS, agent_kind, sha256
from sb3_rlhg.play.store import Store
from wrappers.partners.keyboard import KEY_HELP, KEY_MAPS, KeyPartner, key_map_name

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("sb3_rlhg.play")

#: every key some game uses: a page may send one its game does not use (it is ignored), anything else is garbage
KNOWN_KEYS = frozenset(key for actions, _ in KEY_MAPS.values() for key in actions)

#: websocket close codes (RFC 6455): unsupported data, bad payload, policy violation, too big; the server restarts
CLOSE_BINARY, CLOSE_MALFORMED, CLOSE_POLICY, CLOSE_TOO_BIG, CLOSE_RESTART = 1003, 1007, 1008, 1009, 1012


@dataclass
class StudyConfig:
    """A study's settings.

    :param game: a key of :data:`sb3_rlhg.play.match.PLAY_RATES`
    :param agents: the agent zips, in the order the admin page lists them
    :param games_per_agent: N, the games each participant plays with each agent
    :param rate: steps per second of every game
    :param max_cycles: game length in steps (default: the game's)
    :param admin_token: the admin page's token (default: a random one, printed at start)
    :param participants: the allowed participant ids (default: anyone with a valid id may join)
    :param consent: the consent text shown before the first game
    :param countdown: seconds between showing a game and its first step
    :param flush_seconds: the longest a step waits to be committed to the database
    :param hello_timeout: seconds a new websocket has to send its ``hello`` before it is closed
    :param labels: a label per agent (default: PPO / HRE / RLHG read from the zip)
    :param practice_steps: steps of the practice game before the first agent's games, with the first agent of the
        order (stored with status ``practice``, in no analysis; 0: no practice game)
    :param completion_url: where the thanks page sends the participant (e.g. Prolific's), ``{participant}`` and
        ``{code}`` (the completion code) filled in; None: the page only shows the completion code
    :param runner: where the games are stepped (:mod:`sb3_rlhg.play.runner`): ``thread`` (threads of the server's
        process, the default by measurement), ``process`` (worker processes) or ``loop`` (the event loop, as before)
    :param workers: how many worker threads or processes (0: on the event loop)
    :param inline_games: how many games at most are stepped on the event loop at once (the first participant's game
        takes no hop to a worker), the others in the workers
    """

    game: str
    agents: list[Path]
    games_per_agent: int = 3
    rate: float = 15.0
    max_cycles: int | None = None
    admin_token: str = field(default_factory=lambda: secrets.token_urlsafe(18))
    participants: set[str] | None = None
    consent: str = (
        "You will play a short video game several times, each time with an AI teammate. "
        "Every key you press and every answer you give is recorded, under the id you entered only. "
        "You can stop at any time."
    )
    countdown: float = 3.0
    flush_seconds: float = 0.5
    labels: list[str] | None = None
    hello_timeout: float = 10.0
    practice_steps: int = 100
    completion_url: str | None = None
    runner: str = "thread"
    workers: int = 2
    inline_games: int = 1


class StudyServer:
    """The app's state: the study, its database, the loaded agents, and the games being played."""

    def __init__(self, config: StudyConfig, store: Store) -> None:
        if config.games_per_agent < 1:
            raise ValueError(f"games_per_agent={config.games_per_agent}: expected at least 1")
        if not config.rate > 0:
            raise ValueError(f"rate={config.rate}: expected a positive number of steps per second")
        if not config.agents:
            raise ValueError("A study needs at least one agent zip")
        if config.practice_steps < 0:
            raise ValueError(f"practice_steps={config.practice_steps}: expected 0 (no practice game) or more")
        self.config, self.store = config, store
        self.keys = KEY_HELP[key_map_name(config.game)]
        self.guide = guide(config.game, len(config.agents), config.games_per_agent, config.practice_steps)
        self.key_names = sorted(KEY_MAPS[key_map_name(config.game)][0])  # the page sends only these
        self.policies = [load_agent(path) for path in config.agents]
        labels = config.labels or [agent_kind(path) for path in config.agents]
        agents = [{"label": label, "sha256": sha256(path)} for label, path in zip(labels, config.agents, strict=True)]
        # fails early (before any participant) if an agent does not fit the game
        for index, policy in enumerate(self.policies):
            open_match(config.game, policy, KeyPartner(config.game), config.max_cycles, label=f"agent {index}").close()
        store.check_study({"game": config.game, "games_per_agent": config.games_per_agent, "agents": agents})
        codes = store.set_default("codes", protocol.agent_codes(len(agents)))
        self.agents = [{**a, "code": c, "path": str(p)} for a, c, p in zip(agents, codes, config.agents, strict=True)]
        self.salt = store.set_default("salt", secrets.token_hex(8))  # seeds the games (protocol.game_seed)
        self.recovered = store.recover()
        self.runner = make_runner(
            config.runner, config.game, self.policies, config.agents, config.workers, config.inline_games
        )
        # one writer thread: the database sees the batches in order and the event loop never waits on it
        self.db = ThreadPoolExecutor(max_workers=1, thread_name_prefix="study-db")
        self.playing: dict[str, asyncio.Task] = {}
        #: the server is stopping (a signal, or uvicorn closing the websockets with 1012): games end 'interrupted'
        self.stopping = False

    async def run_db(self, fn: Any, *args: Any) -> Any:
        return await asyncio.get_running_loop().run_in_executor(self.db, fn, *args)

    async def state(self, participant: dict[str, Any]) -> dict[str, Any]:
        """The participant's next page, with what the page needs to show it."""
        done, answered = await self.run_db(self.store.progress, participant["pid"])
        page = self.next_page(participant, done, answered)
        out = {**page, "participant": participant["pid"], "n_agents": len(self.agents), "n_games": self.config.games_per_agent}
        if "agent" in page:
            out["code"] = self.agents[page.pop("agent")]["code"]
            out.pop("agent", None)
        if page["page"] == "consent":
            out["consent"] = self.config.consent
        if page["page"] == "questions":
            out["questions"] = QUESTIONS
        if page["page"] == "play":
            out["guide"] = self.guide
            out["first"] = page["practice"] or (not self.config.practice_steps and page["block"] == 0 and page["round"] == 0)
        if page["page"] == "thanks":
            out["completion_code"] = await self.run_db(
                self.store.set_default, f"completion:{participant['pid']}", completion_code()
            )
            if self.config.completion_url:
                url = self.config.completion_url.replace("{participant}", quote(participant["pid"], safe=""))
                out["completion_url"] = url.replace("{code}", out["completion_code"])
        out["keys"] = self.keys
        out["key_names"] = self.key_names
        return out

    def next_page(self, participant: dict[str, Any], done: dict[int, int], answered: set[int]) -> dict[str, Any]:
        games_per_agent, practice = self.config.games_per_agent, self.config.practice_steps > 0
        return protocol.next_page(participant, done, answered, games_per_agent, practice=practice)

    async def play(self, ws: WebSocket, participant: dict[str, Any], partner: KeyPartner) -> None:
        """Play the participant's next game to its end (or until the page leaves): :func:`sb3_rlhg.play.playing.play_game`."""
        await play_game(self, ws, participant, partner)

    async def stop_games(self) -> None:
        """End every game still being played as 'interrupted' and wait until each has written its steps and summary.

        Called before the runner and the database writer shut down: a game whose handler had not yet ended it (the
        order in which uvicorn ends the websockets and the lifespan is not fixed) would otherwise find both gone and
        lose its summary, staying 'playing' in the database.
        """
        self.stopping = True
        loop = asyncio.get_running_loop()  # (Starlette's TestClient runs each websocket on an event loop of its own)
        await end_games([game for game in self.playing.values() if game.get_loop() is loop])


async def end_games(games: list[asyncio.Task]) -> None:
    """Cancel the games not yet done and wait until each has written its steps and summary. Shielded: a server
    shutting down cancels the caller too, and the games must still commit. A game already told to stop is writing its
    summary: it is not cancelled again. What a game failed with is its done callback's to log (:func:`_log_failure`)."""
    games = [game for game in games if not game.done()]
    for game in games:
        if not game.cancelling():
            game.cancel()
    with anyio.CancelScope(shield=True):
        await asyncio.gather(*games, return_exceptions=True)


def completion_code() -> str:
    """A participant's completion code: 12 random letters and digits (60 bits), shown on the thanks page."""
    return "".join(secrets.choice(_CODE_ALPHABET) for _ in range(12))


def _log_failure(game: asyncio.Task) -> None:
    """A game that failed for another reason than its page leaving is a bug: say so in the server's log."""
    if game.cancelled() or game.exception() is None:
        return
    if not isinstance(game.exception(), (WebSocketDisconnect, RuntimeError)):
        log.error("a game failed", exc_info=game.exception())


async def receive(ws: WebSocket) -> protocol.Hello | protocol.Start | protocol.Key | None:
    """The next validated message; closes the connection (and returns None) on anything invalid."""
    message = await ws.receive()
    if message["type"] == "websocket.disconnect":
        raise WebSocketDisconnect(message.get("code", 1000))
    text = message.get("text")
    if text is None:
        await ws.close(CLOSE_BINARY, "text messages only")
        return None
    if len(text.encode()) > protocol.MAX_MESSAGE_BYTES:
        await ws.close(CLOSE_TOO_BIG, f"messages are at most {protocol.MAX_MESSAGE_BYTES} bytes")
        return None
    try:
        return protocol.CLIENT_MESSAGE.validate_json(text)
    except ValidationError as error:
        await ws.close(CLOSE_MALFORMED, f"invalid message: {error.errors()[0]['msg']}"[:120])
        return None


async def _session_participant(request: Request, x_session_token: str = Header(default="")) -> dict[str, Any]:
    server: StudyServer = request.app.state.server
    found = await server.run_db(server.store.participant_of, x_session_token) if x_session_token else None
    if found is None:
        raise HTTPException(401, "unknown or missing session token (header X-Session-Token): join first")
    return found


#: the participant whose session token the request carries (every participant route needs one)
Participant = Annotated[dict, Depends(_session_participant)]


def create_app(config: StudyConfig, store: Store) -> FastAPI:
    """The study's ASGI app (see the module docstring)."""
    server = StudyServer(config, store)

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI) -> Any:
        yield
        await server.stop_games()
        server.runner.shutdown()
        server.db.shutdown(wait=True)  # the last batches are committed before the process ends

    app = FastAPI(title="sb3-rlhg play", docs_url=None, redoc_url=None, openapi_url=None, lifespan=lifespan)
    app.state.server = server
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.exception_handler(RequestValidationError)
    async def plain_validation_error(request: Request, error: RequestValidationError) -> JSONResponse:
        """A refused request body in plain words (the page shows ``detail`` as it is), not pydantic's error list."""
        if request.url.path == "/api/join":
            detail = f"Please enter the participant id you were given ({protocol.PARTICIPANT_ID_RULE})."
        else:
            fields = [(".".join(str(p) for p in e["loc"][1:]) or "the request", e["msg"]) for e in error.errors()]
            detail = "; ".join(f"{where}: {msg}" for where, msg in fields)
        return JSONResponse({"detail": detail}, status_code=422)

    @app.get("/")
    async def index() -> FileResponse:
        return FileResponse(STATIC / "index.html")

    @app.get("/admin")
    async def admin_page() -> FileResponse:
        return FileResponse(STATIC / "admin.html")

    @app.post("/api/join")
    async def join(body: protocol.Join) -> dict[str, Any]:
        if config.participants is not None and body.participant not in config.participants:
            raise HTTPException(403, f"participant id {body.participant!r} is not on this study's list")
        participant, token = await server.run_db(store.join, body.participant)
        return {"token": token, "state": await server.state(participant)}

    @app.get("/api/state")
    async def state(participant: Participant) -> dict[str, Any]:
        return await server.state(participant)

    @app.post("/api/consent")
    async def consent(participant: Participant) -> dict[str, Any]:
        n_agents = len(server.agents)
        await server.run_db(store.consent, participant["pid"], lambda n: protocol.agent_order(n, n_agents))
        return await server.state(await server.run_db(store.participant, participant["pid"]))

    @app.post("/api/answers")
    async def answer(body: protocol.Answers, participant: Participant) -> dict[str, Any]:
        now = await server.state(participant)
        if now["page"] != "questions":
            raise HTTPException(409, f"no questions to answer now: the participant's next page is {now['page']!r}")
        items = body.model_dump()
        comment = items.pop("comment")
        agent = participant["agent_order"][now["block"]]
        await server.run_db(store.add_answers, participant["pid"], agent, now["block"], items, comment)
        return await server.state(participant)

    @app.websocket("/ws")
    async def play(ws: WebSocket) -> None:
        await ws.accept()
        game: asyncio.Task | None = None
        partner = KeyPartner(config.game)
        try:
            try:
                hello = await asyncio.wait_for(receive(ws), config.hello_timeout)
            except TimeoutError:  # a silent socket holds no game: do not keep it open
                await ws.close(CLOSE_POLICY, f"no hello within {config.hello_timeout:g} s")
                return
            if hello is None:
                return
            participant = await server.run_db(store.participant_of, hello.token) if isinstance(hello, protocol.Hello) else None
            if participant is None:
                await ws.close(CLOSE_POLICY, "the first message must be hello with a valid session token")
                return
            pid = participant["pid"]
            if pid in server.playing and not server.playing[pid].done():
                await ws.close(CLOSE_POLICY, "this participant is already playing in another window")
                return
            await ws.send_json({"type": "state", "state": await server.state(participant)})
            while True:
                message = await receive(ws)
                if message is None:
                    return
                if isinstance(message, protocol.Key):
                    if message.key not in partner.key_actions:
                        if message.key in KNOWN_KEYS:
                            continue  # another game's key (e.g. space in Tag): nothing to do
                        await ws.close(CLOSE_MALFORMED, f"key {message.key!r} is not a key of any game")
                        return
                    partner.press(message.key) if message.down else partner.release(message.key)
                elif isinstance(message, protocol.Start) and (game is None or game.done()):
                    elsewhere = server.playing.get(pid)
                    if elsewhere is not None and not elsewhere.done():
                        await ws.close(CLOSE_POLICY, "this participant is already playing in another window")
                        return
                    participant = await server.run_db(store.participant_of, hello.token)
                    if participant is None:  # withdrawn (their rows deleted) while their page was open
                        await ws.close(CLOSE_POLICY, "this session has ended: the participant was withdrawn")
                        return
                    game = asyncio.create_task(server.play(ws, participant, partner))
                    game.add_done_callback(_log_failure)
                    server.playing[pid] = game
                elif isinstance(message, protocol.Hello):
                    await ws.close(CLOSE_POLICY, "hello is only the first message")
                    return
        except WebSocketDisconnect as closed:
            if closed.code == CLOSE_RESTART:  # uvicorn closes every websocket with 1012 when it stops
                server.stopping = True
        finally:
            if game is not None:
                await end_games([game])

    @app.get("/api/admin/summary", dependencies=[Depends(require_admin)])
    async def summary() -> JSONResponse:
        return JSONResponse(await server.run_db(report.admin_summary, store, server.agents))

    @app.get("/api/admin/games.csv", dependencies=[Depends(require_admin)])
    async def games_csv() -> Response:
        text = await server.run_db(report.games_csv, store, server.agents)
        return Response(text, media_type="text/csv", headers={"Content-Disposition": "attachment; filename=games.csv"})

    @app.get("/api/admin/plot.png", dependencies=[Depends(require_admin)])
    async def plot() -> Response:
        png = await server.run_db(report.plot_png, store, server.agents)
        return Response(png, media_type="image/png")

    add_withdraw_route(app, server)
    return app


def serve(config: StudyConfig, data: str, host: str = "127.0.0.1", port: int = 8765) -> None:
    """Run the study's server until stopped (Ctrl-C)."""
    import uvicorn

    from sb3_rlhg.play.store import database_url

    store = Store(database_url(data))
    app = create_app(config, store)
    server: StudyServer = app.state.server
    print(f"sb3-rlhg play: {config.game}, {len(server.agents)} agents, {config.games_per_agent} games each; data {store.url}")
    if server.recovered:
        print(f"  {server.recovered} game(s) interrupted by the last stop are marked 'interrupted' and will be played again")
    print(f"  participants: http://{host}:{port}/")
    print(f"  admin:        http://{host}:{port}/admin   token {config.admin_token}")

    class Server(uvicorn.Server):
        def handle_exit(self, sig: int, frame: Any) -> None:
            server.stopping = True  # before uvicorn closes the websockets: their games end 'interrupted', not 'left'
            super().handle_exit(sig, frame)

    settings = uvicorn.Config(app, host=host, port=port, log_level="warning", ws_max_size=protocol.MAX_MESSAGE_BYTES * 4)
    Server(settings).run()
