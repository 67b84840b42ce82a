"""The gateway's pure parts: error codes to HTTP statuses, request models to the client's types, jobs."""

from __future__ import annotations

import threading

import pytest
from pydantic import ValidationError

from sarathi_core.client import types as t
from sarathi_core.framework.errors import CancelledError, ErrorCode, IKError, InvalidRequestError
from sarathi_core.gateway import models
from sarathi_core.gateway.errors import HTTP_STATUS, GatewayError, body_of, http_status
from sarathi_core.gateway.jobs import CANCELLED, FAILED, SUCCEEDED, JobRegistry


def test_every_error_code_has_a_status_and_a_readable_body():
    for code in ErrorCode:
        if code in (ErrorCode.UNDEFINED, ErrorCode.SUCCESS, ErrorCode.FAILURE):
            continue
        assert code in HTTP_STATUS, code
    assert all(400 <= s < 600 for s in HTTP_STATUS.values())
    assert http_status(InvalidRequestError("x")) == 400
    assert http_status(IKError("x")) == 422
    assert http_status(GatewayError("no job", "list them", http_status=404)) == 404
    status, body = body_of(IKError("no solution", hint="move the target"))
    assert status == 422 and body == {
        "code": -41,
        "code_name": "NO_IK_SOLUTION",
        "message": "no solution",
        "hint": "move the target",
        "status": 422,
    }


def test_request_models_refuse_wrong_types_nan_and_unknown_fields():
    ok = models.MoveToRequest.model_validate(
        {"key_points": [{"type": "joint", "positions_rad": [0, 1.5]}, {"type": "pose", "xyz_m": [0.5, 0, 0.4]}]}
    )
    joint, pose = (p.to_client() for p in ok.key_points)
    assert isinstance(joint, t.JointKeyPoint) and joint.positions.tolist() == [0.0, 1.5]
    assert isinstance(pose, t.PoseKeyPoint) and pose.quat_xyzw.tolist() == [0, 0, 0, 1]
    for bad in (
        {"key_points": []},
        {"key_points": [{"type": "joint", "positions_rad": ["0.1"]}]},
        {"key_points": [{"type": "joint", "positions_rad": [float("nan")]}]},
        {"key_points": [{"type": "joint", "positions_rad": [0.1]}], "velocity_scaling": 2},
        {"key_points": [{"type": "joint", "positions_rad": [0.1]}], "extra": 1},
        {"key_points": [{"type": "joint", "positions_rad": [1e9]}]},
    ):
        with pytest.raises(ValidationError):
            models.MoveToRequest.model_validate(bad)
    with pytest.raises(InvalidRequestError):  # the client library's own check: not a unit quaternion
        models.PoseKeyPoint(type="pose", xyz_m=[0.5, 0, 0.4], quat_xyzw=[1, 1, 0, 0]).to_client()
    box = models.Obstacle(id="crate", kind="box", dimensions_m=[0.1, 0.2, 0.3], xyz_m=[0.3, 0, 0.1]).to_client()
    assert box.parts[0].dimensions == (0.1, 0.2, 0.3)


class Handle:
    def __init__(self, outcome=None, error=None):
        self.outcome, self.error, self.ended = outcome, error, threading.Event()

    def result(self):
        self.ended.wait(5.0)
        if self.error is not None:
            raise self.error
        return self.outcome

    def cancel(self, timeout=None):
        self.error = CancelledError("cancelled", hint="send a new goal")
        self.ended.set()
        return True


def test_jobs_end_in_their_outcome_and_the_oldest_ended_go_first():
    changes = []
    jobs = JobRegistry(keep=2, on_change=lambda job: changes.append((job.id, job.state)))
    done, failed, cancelled = jobs.new("plan"), jobs.new("move_to"), jobs.new("move_to")
    handles = [Handle(outcome="path"), Handle(error=IKError("no", hint="h")), Handle()]
    for job, handle in zip((done, failed, cancelled), handles):
        job.start(handle)
    handles[0].ended.set()
    handles[1].ended.set()
    cancelled.cancel(5.0)
    for job in (done, failed, cancelled):
        assert job.wait(5.0)
    assert (done.state, done.value) == (SUCCEEDED, "path")
    assert failed.state == FAILED and failed.error.code == ErrorCode.NO_IK_SOLUTION
    assert cancelled.state == CANCELLED
    assert (cancelled.id, CANCELLED) in changes
    jobs.new("plan")  # three ended, two kept
    assert jobs.get(done.id) is None and jobs.get(cancelled.id) is cancelled


def test_the_pure_parts_load_no_rclpy():
    import subprocess
    import sys

    code = (
        "import sys, sarathi_core.gateway.app, sarathi_core.gateway.models, sarathi_core.gateway.jobs; "
        "sys.exit('rclpy' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
