"""summary.json's ``online``, typed (lfd.app.online_summary): the same keys as before, read as attributes."""

from __future__ import annotations

import json
from dataclasses import dataclass

from lfd.app.online_summary import ArmAvoidance, MatchedTask, OnlineSummary
from lfd.app.summary import RunSummary
from lfd.types import Matched

AVOIDED = {
    "feasible": True,
    "why": "",
    "min_clearance_m": 0.031,
    "max_deviation_m": 0.06,
    "iterations": 4,
    "learned_path": [[0.0, 0.0, 0.0]],
    "path": [[0.0, 0.0, 0.1]],
}


def _executed(assembly) -> OnlineSummary:
    matched = Matched(assembly, assembly.version, 0.125, {"A": "A", "B": "B"}, [])
    s = OnlineSummary(MatchedTask.of(matched), obstacles=["shelf"])
    s.perceived = [{"name": "A", "position": [0.1, 0.2, 0.0], "yaw_deg": None, "size": [0.05, 0.05, 0.05]}]
    s.predicted_success, s.predicted_checks = True, {"no_collision": True}
    s.avoidance = {"left": ArmAvoidance.from_details(AVOIDED)}
    s.seconds_to_question = 1.5
    s.decision, s.decision_by, s.seconds_to_decision, s.seconds_asking = "accepted", "preset-yes", 1.6, 0.0
    s.decided_at = "2026-12-22T00:00:00+00:00"
    s.success, s.checks, s.details = False, {"no_collision": True, "placed": False}, {"placed": {"A": 0.02}}
    return s


def test_an_executed_phase_writes_exactly_the_keys_it_wrote_as_a_dict(assembly):
    out = _executed(assembly).to_json()
    assert list(out) == [
        "task",
        "version",
        "score",
        "assignment",
        "obstacles",
        "perceived",
        "predicted_success",
        "predicted_checks",
        "avoidance",
        "seconds_to_question",
        "decision",
        "decision_by",
        "seconds_to_decision",
        "seconds_asking",
        "decided_at",
        "success",
        "checks",
        "details",
    ]
    assert (out["task"], out["version"], out["score"]) == (assembly.name, assembly.version, 0.125)
    # the paths are the run log's; an empty why and a zero are values, not missing keys
    assert out["avoidance"] == {"left": {k: v for k, v in AVOIDED.items() if k not in ("learned_path", "path")}}
    assert out["seconds_asking"] == 0.0 and "animation" not in out and "refused" not in out


def test_a_phase_stopped_at_the_preview_leaves_the_rest_out(assembly):
    s = OnlineSummary(MatchedTask(assembly.name, assembly.version, 0.5, {}))
    s.predicted_success, s.predicted_checks, s.decision = False, {"no_collision": False}, "not asked"
    summary = RunSummary(stage="online", paths={}, online=s)
    assert summary.to_json()["online"] == {
        "task": assembly.name,
        "version": assembly.version,
        "score": 0.5,
        "assignment": {},
        "predicted_success": False,
        "predicted_checks": {"no_collision": False},
        "decision": "not asked",
    }
    assert (
        f"  online: matched {assembly.name!r} (score 0.500), decision not asked, success None (failed: no_collision)"
        in (summary.report().splitlines())
    )


def test_the_report_reads_the_execution_s_checks_and_the_file_is_strict_json(tmp_path, assembly):
    s = _executed(assembly)
    s.matched.score = float("nan")
    summary = RunSummary(stage="online", paths={}, online=s)
    assert "decision accepted, success False (failed: placed)" in summary.report()
    summary.write(tmp_path / "summary.json")
    back = json.loads((tmp_path / "summary.json").read_text(), parse_constant=_not_json)
    assert back["online"]["score"] is None and back["online"]["avoidance"]["left"]["iterations"] == 4


def _not_json(constant: str) -> None:
    raise AssertionError(f"summary.json holds {constant}, which is not JSON")


def test_adding_an_arm_s_avoidance_key_is_one_field():
    @dataclass
    class Reached(ArmAvoidance):
        reach_m: float | None = None  # the one line that writes online.avoidance.<arm>.reach_m

    part = Reached.from_details({**AVOIDED, "reach_m": 0.9, "unknown": 1})
    assert part.to_json()["reach_m"] == 0.9 and "unknown" not in part.to_json()
    assert "reach_m" not in ArmAvoidance.from_details({**AVOIDED, "reach_m": 0.9}).to_json()
