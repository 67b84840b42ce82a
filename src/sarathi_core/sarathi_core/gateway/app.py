"""The gateway's FastAPI application: every public operation of Sarathi as a REST endpoint under
``/v1``, long operations as jobs, and the WebSocket stream ``/v1/stream``.

`build_app` takes a `Backend`: the client library's `Sarathi` (every operation goes through it,
so HTTP clients get exactly the checks, errors and hints of Python clients) and `Admin`, the
lifecycle and parameter listings of the components. It imports no rclpy: the node builds the
backend. Errors are answered as ``{"code", "code_name", "message", "hint", "status"}`` with the
status `errors.http_status` gives their code.
"""

from __future__ import annotations

import asyncio
import hmac
import logging
from dataclasses import dataclass
from typing import Any, Protocol

from fastapi import FastAPI, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from sarathi_core.client import types as t
from sarathi_core.framework.errors import ErrorCode, SarathiError
from sarathi_core.gateway import models
from sarathi_core.gateway.errors import GatewayError, body_of, error_body
from sarathi_core.gateway.jobs import Job, JobRegistry
from sarathi_core.gateway.stream import TOPICS, StreamHub

logger = logging.getLogger(__name__)
PREFIX = "/v1"
#: paths served without the token (the spec describes the API, it grants nothing)
OPEN_PATHS = ("/openapi.json", "/docs", "/docs/oauth2-redirect")


class Admin(Protocol):
    """What the client library does not offer: listings and lifecycle of the components."""

    def resolve(self, component: str) -> str: ...
    def parameters(self, component: str) -> list[dict[str, Any]]: ...
    def lifecycle(self, component: str) -> tuple[str, list[str]]: ...
    def change_state(self, component: str, transition: str) -> bool: ...


@dataclass
class Backend:
    """What the app serves from. `sarathi`: a `sarathi_core.client.Sarathi`; `name`: the gateway's own
    component name (its lifecycle cannot be changed through itself)."""

    sarathi: Any
    admin: Admin
    jobs: JobRegistry
    hub: StreamHub
    name: str = "gateway"
    cancel_timeout_s: float = 10.0


@dataclass(frozen=True)
class AppOptions:
    """token: required as ``Authorization: Bearer <token>`` (or ``?token=`` on the WebSocket); empty = none.
    max_body_bytes: larger request bodies are refused with 413."""

    token: str = ""
    max_body_bytes: int = 1 << 20


def _error(status: int, code: ErrorCode, message: str, hint: str, **extra: Any) -> JSONResponse:
    return JSONResponse(error_body(code, message, hint, status) | extra, status_code=status)


ERRORS: dict[int | str, dict[str, Any]] = {
    status: {"model": models.ErrorAnswer} for status in (400, 401, 404, 409, 413, 422, 503, 504)
}


# ------------------------------------------------------------- middleware
class Guard:
    """Pure ASGI middleware: the token, and the body size limit (by Content-Length, and by counting
    what a chunked body delivers)."""

    def __init__(self, app: Any, options: AppOptions) -> None:
        self.app, self.options = app, options
        self.fastapi = app

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        if self.options.token and scope["path"] not in OPEN_PATHS and not self._authorised(scope):
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008, "reason": "a valid token is needed"})
                return
            await _error(
                401,
                ErrorCode.INVALID_REQUEST,
                "a valid token is needed",
                "send the gateway's token as 'Authorization: Bearer <token>' (the gateway's `token` parameter)",
            )(scope, receive, send)
            return
        if scope["type"] == "http":
            limit = self.options.max_body_bytes
            length = dict(scope.get("headers") or ()).get(b"content-length")
            if length is not None and (not length.isdigit() or int(length) > limit):
                await _too_big(limit)(scope, receive, send)
                return
            receive = _counting(receive, limit)
            try:
                await self.app(scope, receive, send)
            except _BodyTooBig:
                await _too_big(limit)(scope, receive, send)
            return
        await self.app(scope, receive, send)

    def _authorised(self, scope: dict) -> bool:
        token = self.options.token.encode()
        headers = dict(scope.get("headers") or ())
        given = headers.get(b"authorization", b"")
        if given.startswith(b"Bearer ") and hmac.compare_digest(given[7:], token):
            return True
        if scope["type"] == "websocket":
            from urllib.parse import parse_qs

            query = parse_qs(scope.get("query_string", b"").decode(errors="replace"))
            return any(hmac.compare_digest(v.encode(), token) for v in query.get("token", []))
        return False


class _BodyTooBig(Exception):
    pass


def _too_big(limit: int) -> JSONResponse:
    return _error(
        413,
        ErrorCode.INVALID_REQUEST,
        f"the request body is larger than {limit} bytes",
        "send less (the gateway's `max_body_bytes` parameter sets the limit)",
    )


def _counting(receive: Any, limit: int) -> Any:
    seen = 0

    async def wrapped() -> dict:
        nonlocal seen
        message = await receive()
        if message["type"] == "http.request":
            seen += len(message.get("body", b""))
            if seen > limit:
                raise _BodyTooBig()
        return message

    return wrapped


# ------------------------------------------------------------------- app
def build_app(backend: Backend, options: AppOptions | None = None) -> Guard:
    """The ASGI application (FastAPI under the `Guard`); ``.fastapi`` is the FastAPI object."""
    options = options or AppOptions()
    app = FastAPI(
        title="Sarathi gateway",
        version="1.0.0",
        description="Sarathi's public interface over HTTP/JSON: motion planning and control of the robot. "
        "Units are SI (rad, m, s; quaternions x, y, z, w). Long operations answer 202 with a job: follow "
        "it on the WebSocket /v1/stream or by GET /v1/jobs/{id}, cancel it by DELETE. Every error is a "
        "JSON body with Sarathi's error code, message and hint.",
        redoc_url=None,
    )
    sarathi, jobs, hub = backend.sarathi, backend.jobs, backend.hub

    # ---------------------------------------------------------- errors
    @app.exception_handler(SarathiError)
    async def sarathi_error(request: Request, exc: SarathiError) -> JSONResponse:
        status, body = body_of(exc)
        return JSONResponse(body, status_code=status)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        errors = exc.errors()
        if any(e.get("type") == "json_invalid" for e in errors):
            return _error(
                400,
                ErrorCode.INVALID_REQUEST,
                "the request body is not valid JSON",
                "send a JSON object with 'Content-Type: application/json'; /docs shows each body",
            )
        detail = [
            {"where": ".".join(str(p) for p in e.get("loc", ())), "problem": e.get("msg", "")} for e in errors[:20]
        ]
        first = detail[0] if detail else {"where": "body", "problem": "invalid"}
        return _error(
            422,
            ErrorCode.INVALID_REQUEST,
            f"{first['where']}: {first['problem']}",
            "see the request's schema in /openapi.json (or /docs)",
            detail=detail,
        )

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        if exc.status_code == 404:
            return _error(
                404,
                ErrorCode.INVALID_REQUEST,
                f"no endpoint {request.method} {request.url.path}",
                "the endpoints are listed in /openapi.json (or /docs)",
            )
        if exc.status_code == 405:
            return _error(
                405,
                ErrorCode.INVALID_REQUEST,
                f"{request.url.path} does not take {request.method}",
                "the methods of each endpoint are in /openapi.json",
            )
        return _error(exc.status_code, ErrorCode.INVALID_REQUEST, str(exc.detail), "see /openapi.json")

    @app.exception_handler(Exception)
    async def bug(request: Request, exc: Exception) -> JSONResponse:
        logger.exception("%s %s raised", request.method, request.url.path)
        return _error(
            500,
            ErrorCode.FAILURE,
            f"the gateway raised {type(exc).__name__}: {exc}",
            "this is a bug; the gateway's log has the traceback",
        )

    # ------------------------------------------------------------ jobs
    def job_answer(job: Job, include_trajectory: bool = False) -> models.Job:
        error = None
        if job.error is not None:
            error = models.ErrorAnswer(**error_body(job.error.code, job.error.message, job.error.hint))
        return models.Job(
            id=job.id,
            kind=job.kind,
            state=job.state,
            created_s=job.created_s,
            ended_s=job.ended_s,
            feedback=models.feedback(job.feedback) if job.feedback is not None else None,
            result=models.result(job.value, include_trajectory) if job.value is not None else None,
            error=error,
            href=f"{PREFIX}/jobs/{job.id}",
        )

    def submit(kind: str, call: Any) -> JSONResponse:
        job = jobs.new(kind)
        try:
            handle = call(job.on_feedback)
        except BaseException:
            jobs.drop(job)
            raise
        job.start(handle)
        location = {"Location": f"{PREFIX}/jobs/{job.id}"}
        return JSONResponse(job_answer(job).model_dump(), status_code=202, headers=location)

    def the_job(job_id: str) -> Job:
        job = jobs.get(job_id)
        if job is None:
            raise GatewayError(
                f"no job '{job_id}'", "GET /v1/jobs lists the jobs (the latest that ended are kept)", http_status=404
            )
        return job

    def key_points(points: list[Any]) -> tuple[Any, ...]:
        return tuple(p.to_client() for p in points)

    def start(values: list[float] | None) -> t.JointKeyPoint | None:
        return None if values is None else t.joint(values)

    accepted: dict[int | str, dict[str, Any]] = {
        202: {"model": models.Job, "description": "Accepted: the job, to follow by its id."},
        **ERRORS,
    }

    @app.post(f"{PREFIX}/move_to", status_code=202, responses=accepted, tags=["motion"])
    def move_to(body: models.MoveToRequest) -> JSONResponse:
        """Plan through the key points, time and move (`/sarathi/move_to`). Answers at once with a job."""
        points, first = key_points(body.key_points), start(body.start_rad)
        return submit(
            "move_to",
            lambda on_feedback: sarathi.move_to(
                *points,
                planner=body.planner,
                generator=body.generator,
                controller=body.controller,
                velocity_scaling=body.velocity_scaling,
                acceleration_scaling=body.acceleration_scaling,
                planning_time=body.planning_time_s,
                plan_only=body.plan_only,
                start=first,
                on_feedback=on_feedback,
                wait=False,
            ),
        )

    @app.post(f"{PREFIX}/plan", status_code=202, responses=accepted, tags=["motion"])
    def plan(body: models.PlanRequest) -> JSONResponse:
        """A collision-free path through the key points, nothing moved (`/sarathi/plan_path`). A job."""
        points, first = key_points(body.key_points), start(body.start_rad)
        return submit(
            "plan",
            lambda on_feedback: sarathi.plan(
                *points,
                planner=body.planner,
                planning_time=body.planning_time_s,
                start=first,
                on_feedback=on_feedback,
                wait=False,
            ),
        )

    @app.post(f"{PREFIX}/execute", status_code=202, responses=accepted, tags=["motion"])
    def execute(body: models.ExecuteRequest) -> JSONResponse:
        """Move along a path: a finished plan or move_to job's, or waypoints (`/sarathi/execute_path`). A job."""
        if body.job:
            source = the_job(body.job)
            if source.value is None or not isinstance(source.value, (t.PlanResult, t.MoveResult)):
                raise GatewayError(
                    f"job '{body.job}' ({source.kind}, {source.state}) has no path to execute",
                    "give a succeeded plan or move_to (plan_only) job",
                    http_status=409,
                    code=ErrorCode.INVALID_REQUEST,
                )
            item: Any = source.value
        elif body.path_rad:
            item = t.waypoints(body.path_rad, body.joint_names)
        else:
            raise GatewayError("execute needs a job or path_rad", "give the id of a succeeded plan job, or waypoints")
        return submit(
            "execute",
            lambda on_feedback: sarathi.execute(
                item,
                controller=body.controller,
                velocity_scaling=body.velocity_scaling,
                joint_names=body.joint_names,
                on_feedback=on_feedback,
                wait=False,
            ),
        )

    @app.post(f"{PREFIX}/free_motion", status_code=202, responses=accepted, tags=["motion"])
    def free_motion(body: models.FreeMotionRequest) -> JSONResponse:
        """Straight in joint space to the target, bypassing planning (`/sarathi/free_motion`). A job."""
        target = t.joint(body.positions_rad, body.joint_names)
        return submit(
            "free_motion",
            lambda on_feedback: sarathi.free_motion(
                target,
                velocity_scaling=body.velocity_scaling,
                skip_collision_check=body.skip_collision_check,
                on_feedback=on_feedback,
                wait=False,
            ),
        )

    @app.get(f"{PREFIX}/jobs", tags=["motion"])
    def list_jobs() -> list[models.Job]:
        """Every running job and the latest that ended."""
        return [job_answer(job) for job in jobs.all()]

    @app.get(f"{PREFIX}/jobs/{{job_id}}", responses=ERRORS, tags=["motion"])
    def get_job(
        job_id: str,
        include_trajectory: bool = Query(False, description="Also the trajectory's samples (a move_to's result)."),
    ) -> models.Job:
        """A job's state, latest feedback and, once ended, its result or error."""
        return job_answer(the_job(job_id), include_trajectory)

    @app.delete(f"{PREFIX}/jobs/{{job_id}}", responses=ERRORS, tags=["motion"])
    def cancel_job(job_id: str) -> models.Job:
        """Cancel a job (the robot is brought to rest) and answer once it has ended."""
        job = the_job(job_id)
        job.cancel(backend.cancel_timeout_s)
        return job_answer(job)

    @app.post(f"{PREFIX}/stop", responses=ERRORS, tags=["motion"])
    def stop() -> models.Message:
        """Stop the robot now (`/sarathi/stop`)."""
        return models.Message(message=sarathi.stop())

    @app.post(f"{PREFIX}/reset", responses=ERRORS, tags=["motion"])
    def reset(body: models.ResetRequest | None = None) -> models.Message:
        """Clear the latched fault once its cause is gone (`/sarathi/reset`); `robot`: the robot's link too."""
        return models.Message(message=sarathi.reset(robot=body.robot if body else False))

    # ----------------------------------------------------------- scene
    @app.get(f"{PREFIX}/scene", responses=ERRORS, tags=["scene"])
    def get_scene() -> models.Scene:
        """The planning scene (obstacles in the robot's base frame)."""
        return models.scene(sarathi.get_scene())

    @app.put(f"{PREFIX}/scene", responses=ERRORS, tags=["scene"])
    def set_scene(body: models.SceneRequest) -> models.SceneChange:
        """Load a scene file, or replace (or add to) the obstacles."""
        if body.file_path and body.objects:
            raise GatewayError("give a file_path or objects, not both", "one request per scene change")
        what = body.file_path or [o.to_client() for o in body.objects]
        return models.scene_change(sarathi.set_scene(what, mode=body.mode))

    @app.post(f"{PREFIX}/scene/objects", responses=ERRORS, tags=["scene"])
    def add_object(body: models.Obstacle) -> models.SceneChange:
        """Add one obstacle (replacing one of the same id)."""
        return models.scene_change(sarathi.set_scene(body.to_client(), mode="add"))

    @app.delete(f"{PREFIX}/scene/objects/{{object_id}}", responses=ERRORS, tags=["scene"])
    def remove_object(object_id: str) -> models.SceneChange:
        """Take one obstacle out of the scene."""
        return models.scene_change(sarathi.remove_objects(object_id))

    # ---------------------------------------------------------- robot
    @app.get(f"{PREFIX}/status", responses=ERRORS, tags=["status"])
    def status() -> models.SystemStatus:
        """Every component's status and the latched fault (the event processor's view)."""
        return models.system_status(sarathi.status())

    @app.get(f"{PREFIX}/position", responses=ERRORS, tags=["robot"])
    def position(
        link: str = Query("", max_length=200, description="Link whose pose to give; empty = the tcp."),
    ) -> models.Position:
        """The robot's joints and a link's pose in its base frame."""
        return models.position(sarathi.get_position(link))

    @app.post(f"{PREFIX}/ik", responses=ERRORS, tags=["robot"])
    def solve_ik(body: models.IKRequest) -> models.IKAnswer:
        """Joint values that put a link at a pose (`/sarathi/solve_ik`)."""
        target = t.pose(body.xyz_m, body.quat_xyzw, body.link, body.frame)
        seed = None if body.seed_rad is None else t.joint(body.seed_rad)
        return models.ik_answer(sarathi.solve_ik(target, body.link, seed, body.max_solutions))

    @app.post(f"{PREFIX}/fk", responses=ERRORS, tags=["robot"])
    def solve_fk(body: models.FKRequest) -> models.LinkPose:
        """A link's pose for joint values (`/sarathi/solve_fk`)."""
        return models.link_pose(sarathi.solve_fk(t.joint(body.positions_rad, body.joint_names), body.link))

    # ------------------------------------------------------ components
    @app.get(f"{PREFIX}/components/{{component}}/status", responses=ERRORS, tags=["components"])
    def component_status(component: str) -> models.Component:
        """One component's own status."""
        backend.admin.resolve(component)
        return models.component(sarathi.status(component))

    @app.get(f"{PREFIX}/components/{{component}}/parameters", responses=ERRORS, tags=["components"])
    def list_parameters(component: str) -> list[models.Parameter]:
        """A component's parameters: type, value, range, description."""
        return [models.Parameter(**p) for p in backend.admin.parameters(component)]

    @app.get(f"{PREFIX}/components/{{component}}/parameters/{{name}}", responses=ERRORS, tags=["components"])
    def get_parameter(component: str, name: str) -> models.ParameterAnswer:
        """One parameter's value."""
        backend.admin.resolve(component)
        return models.ParameterAnswer(component=component, name=name, value=sarathi.get_parameter(component, name))

    @app.put(f"{PREFIX}/components/{{component}}/parameters/{{name}}", responses=ERRORS, tags=["components"])
    def set_parameter(component: str, name: str, body: models.ParameterSetRequest) -> models.ParameterAnswer:
        """Set a parameter: it takes effect at once where safe and is remembered for the next start."""
        backend.admin.resolve(component)
        sarathi.set_parameter(component, name, body.value)
        return models.ParameterAnswer(component=component, name=name, value=sarathi.get_parameter(component, name))

    @app.get(f"{PREFIX}/components/{{component}}/lifecycle", responses=ERRORS, tags=["components"])
    def lifecycle(component: str) -> models.LifecycleState:
        """A component's lifecycle state and the transitions possible from it."""
        state, transitions = backend.admin.lifecycle(component)
        return models.LifecycleState(component=component, state=state, available_transitions=transitions)

    @app.post(f"{PREFIX}/components/{{component}}/lifecycle", responses=ERRORS, tags=["components"])
    def change_lifecycle(component: str, body: models.LifecycleRequest) -> models.LifecycleState:
        """Run a lifecycle transition of a component (not of the gateway itself: it would stop serving)."""
        if component.rsplit("/", 1)[-1] == backend.name:
            raise GatewayError(
                f"the gateway does not change its own lifecycle ({body.transition})",
                "use './sarathi lifecycle gateway ...' (or ROS) for the gateway itself",
                http_status=409,
            )
        if not backend.admin.change_state(component, body.transition):
            state, transitions = backend.admin.lifecycle(component)
            raise SarathiError(
                f"{component} could not {body.transition} (it is {state})",
                hint="its status says why: GET /v1/components/{name}/status",
                code=ErrorCode.NOT_READY,
            )
        state, transitions = backend.admin.lifecycle(component)
        return models.LifecycleState(component=component, state=state, available_transitions=transitions)

    # ----------------------------------------------------------- stream
    @app.websocket(f"{PREFIX}/stream")
    async def stream(websocket: WebSocket, topics: str = "") -> None:
        """Joint states (thinned to the gateway's joint_state_rate_hz), reports, events and job progress, each a
        JSON text message with its "type"; ``?topics=joint_states,jobs`` subscribes to some."""
        wanted = {s for s in topics.split(",") if s} or set(TOPICS)
        unknown = wanted - set(TOPICS)
        await websocket.accept()
        if unknown:
            await websocket.send_json(
                {
                    "type": "error",
                    **error_body(
                        ErrorCode.INVALID_REQUEST, f"unknown topics {sorted(unknown)}", f"topics: {', '.join(TOPICS)}"
                    ),
                }
            )
            await websocket.close(code=1008)
            return
        subscriber = hub.subscribe(wanted)
        reader = asyncio.ensure_future(websocket.receive_text())
        try:
            while True:
                getter = asyncio.ensure_future(subscriber.queue.get())
                done, _ = await asyncio.wait({getter, reader}, return_when=asyncio.FIRST_COMPLETED)
                if reader in done:  # the client may send nothing but a close
                    getter.cancel()
                    reader.result()
                    reader = asyncio.ensure_future(websocket.receive_text())
                    continue
                await websocket.send_text(getter.result())
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            reader.cancel()
            hub.unsubscribe(subscriber)

    return Guard(app, options)
