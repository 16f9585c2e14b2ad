"""Agent version files: the registry, validation errors, sha256-checked checkpoints (learned skills' checkpoint
directories included), the hierarchical agent's params (only differences from the defaults, every key validated,
only_tactic from the env name), the simple agents."""

import dataclasses
import hashlib
import os
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from agent import hierarchical
from agent.simple import GoalGuardAgent, predict_crossing_y
from agent.versions import (
    PROJECT_ROOT,
    AgentVersionError,
    build_agent,
    file_sha256,
    load_version_file,
    registered_versions,
    resolve_participant,
)
from arena.match import LocalPlayer, play_match
from arena.world import AirHockeyWorld
from control.params import ParamError, differences
from policies.learned import CheckpointError, LearnedSkill
from tests.policies.helpers import export_tiny_defend


def _env_info(env_name: str) -> dict:
    """A hand-made env_info with what the hierarchical agent reads (the challenge's observation layout)."""
    return {"env_name": env_name, "robot": {"n_joints": 7}, "joint_pos_ids": list(range(6, 13)),
            "joint_vel_ids": list(range(13, 20)), "opponent_ee_ids": list(range(20, 23))}


def test_shipped_versions_load_and_build():
    versions = registered_versions()
    assert {"guard", "statue"} <= set(versions)
    world = AirHockeyWorld("iiwa14", 2)
    for v in versions.values():
        agent = build_agent(v, world.env_info(1))
        agent.reset()
        assert np.asarray(agent.draw_action(world.observe(1))).shape == (2, 7)


def test_module_function_participant():
    v = resolve_participant("agent.simple:build_hold_agent")
    assert v.factory == "agent.simple:build_hold_agent" and v.params == {}


@pytest.mark.parametrize("text, message", [
    ("name: x\nfactory: a:b\nthresholds: 1\n", "unknown fields"),
    ("name: Bad Name\nfactory: a:b\n", "must match"),
    ("name: x\nfactory: nocolon\n", "module:function"),
    ("name: x\nfactory: a:b\nversion: 0\n", "positive integer"),
    ("name: x\nfactory: a:b\ninterpolation_order: 9\n", "interpolation_order"),
    ("name: x\nfactory: a:b\ncheckpoints: [{path: a.zip}]\n", "checkpoints[0]"),
    ("name: x\nfactory: a:b\nparams: [1, 2]\n", "params must be a mapping"),
    ("name: x\nfactory: [a:b\n", "malformed YAML"),
    ("- just a list\n", "must be a mapping"),
])
def test_malformed_version_files_are_clear_errors(tmp_path, text, message):
    path = tmp_path / "v.yaml"
    path.write_text(text)
    with pytest.raises(AgentVersionError, match=message.replace("[", r"\[")):
        load_version_file(path)


def test_unknown_version_names_the_shipped_ones():
    with pytest.raises(AgentVersionError, match="unknown agent version 'nosuch'; shipped: .*guard"):
        resolve_participant("nosuch")


def test_checkpoint_sha256_is_verified(tmp_path):
    ckpt = tmp_path / "policy.zip"
    ckpt.write_bytes(b"weights")
    good = hashlib.sha256(b"weights").hexdigest()
    path = tmp_path / "v.yaml"
    path.write_text(f"name: learned\nfactory: agent.simple:build_hold_agent\n"
                    f"checkpoints: [{{path: {ckpt}, sha256: {good}}}]\n")
    load_version_file(path).verify_checkpoints()
    ckpt.write_bytes(b"tampered")
    with pytest.raises(AgentVersionError, match="has sha256"):
        load_version_file(path).verify_checkpoints()
    ckpt.unlink()
    with pytest.raises(AgentVersionError, match="not found"):
        load_version_file(path).verify_checkpoints()


def test_crossing_prediction_folds_rim_bounces():
    assert predict_crossing_y(1.5, 0.0, -1.0, 0.0, 0.7) == pytest.approx(0.0)
    assert predict_crossing_y(1.5, 0.0, 1.0, 0.0, 0.7) is None
    bounce_y = 0.519 - 0.03165
    # aimed to hit the rim halfway: comes back to the centre line
    y = predict_crossing_y(1.5, 0.0, -1.0, 2 * bounce_y / 0.8, 0.7)
    assert y == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("vy", [0.0, 0.25, -0.4])
def test_goal_guard_blocks_shots_at_its_goal(vy):
    world = AirHockeyWorld("iiwa14", 1)
    guard = GoalGuardAgent(world.env_info(1))
    world.reset(puck_position=(0.5, 0.0), puck_velocity=(-1.5, vy, 0.0))
    for _ in range(100):
        world.step([guard.draw_action(world.observe(1))])
        x, y, _ = world.puck_state()[0]
        assert not (x < -0.974 and abs(y) < 0.125), "conceded"
        assert all(v <= 0 for v in world.constraint_worst(1).values())


def test_two_guards_play_without_penalties():
    world = AirHockeyWorld("iiwa14", 2)
    players = (LocalPlayer(GoalGuardAgent(world.env_info(1))), LocalPlayer(GoalGuardAgent(world.env_info(2))))
    result = play_match(players, steps=400, seed=2)
    assert result.forfeit is None
    # the constraint kinds only: computation-time points depend on the machine's load, not on the agent
    for report in result.violations:
        assert {k: v["points"] for k, v in report.items() if k != "computation_time"} == {
            "joint_pos": 0.0, "joint_vel": 0.0, "ee": 0.0, "link": 0.0}


@pytest.mark.parametrize(("params", "message"), [
    ({"skills": {"hit": {"hit_speed": 5.0}}}, r"skills\.hit\.hit_speed must be in \[0\.1, 3\.0\], got 5\.0"),
    ({"skills": {"hit": {"timing": "yes"}}}, r"skills\.hit\.timing must be true or false, got 'yes'"),
    ({"skills": {"prepare": {"push_ratioo": 1.0}}}, r"unknown parameter 'skills\.prepare\.push_ratioo'"),
    ({"skills": {"dance": {}}}, r"unknown parameter 'skills\.dance'"),
    ({"skills": {"home": [0.7]}}, r"skills\.home must be a mapping"),
    ({"filter": {"latency_steps": 1.0}}, r"filter\.latency_steps must be an integer, got 1\.0"),
    ({"filter": {"estimate_latency": 1}}, r"filter\.estimate_latency must be true or false"),
    ({"strategy": {"fault_time": 15.0}}, r"strategy\.fault_time must be in \[1\.0, 14\.9\], got 15\.0"),
    ({"strategy": 3}, r"parameter 'strategy' must be a mapping"),
    ({"learned": {"hit": {"done_after": 1.0}}}, r"learned\.hit\.checkpoint is required"),
    ({"learned": {"hit": {"checkpoint": "a.zip", "done_after": 0.0}}}, r"learned\.hit\.done_after must be in"),
    ({"learned": {"hit": {"checkpoint": "a.zip", "every": 1}}}, r"unknown parameter 'learned\.hit\.every'"),
    ({"atacom_config": {"ee_x_upperr": 1.4}}, r"atacom_config.*ee_x_upperr"),
    ({"atacom_config": 3}, r"atacom_config' must be a path or a mapping"),
    ({"only_tactic": "dance"}, r"only_tactic' must be null or one of \['auto', 'defend'"),
    ({"thresholds": {}}, r"unknown parameter 'thresholds'"),
])
def test_agent_params_name_the_bad_key(params: dict, message: str) -> None:
    with pytest.raises(ParamError, match=message):
        hierarchical.validate_params(params)


def test_shipped_hierarchical_versions_hold_only_their_differences() -> None:
    defaults = hierarchical.AgentParams()
    for version in registered_versions().values():
        if version.factory != "agent.hierarchical:build_agent":
            continue
        params = hierarchical.validate_params(version.params)
        for section in ("filter", "strategy"):
            given = version.params.get(section) or {}
            assert differences(getattr(params, section)) == given, (version.name, section)
        for state, given in (version.params.get("skills") or {}).items():
            assert differences(params.skills[state]) == given, (version.name, state)
            assert given, f"{version.name}: skills.{state} is empty"
    assert hierarchical.validate_params(registered_versions()["baseline"].params) == defaults


def test_complete_params_and_only_the_differences_build_the_same_agent() -> None:
    """Every key written out at its default, and nothing at all, give equal params and equal commands."""
    defaults = hierarchical.AgentParams()
    complete = {"filter": dataclasses.asdict(defaults.filter), "strategy": dataclasses.asdict(defaults.strategy),
                "skills": {k: dataclasses.asdict(v) for k, v in defaults.skills.items()},
                "atacom_config": dict(defaults.atacom_config), "only_tactic": "auto"}
    assert hierarchical.validate_params(complete) == defaults
    aggressive = registered_versions()["aggressive"].params
    assert hierarchical.validate_params(aggressive).skills["hit"] == dataclasses.replace(
        defaults.skills["hit"], hit_speed=0.9, backoff=0.15)
    info = _env_info("tournament")
    a, b = hierarchical.build_agent(info), hierarchical.build_agent(info, **complete)
    obs = np.zeros(23)
    obs[0:2] = (1.0, 0.1)
    obs[6:13] = (0.0, 0.7, 0.0, -1.4, 0.0, 1.0, 0.0)
    for _ in range(3):
        assert np.array_equal(a.draw_action(obs), b.draw_action(obs))


@pytest.mark.parametrize(("env_name", "only_tactic", "expected"), [
    ("7dof-defend", "auto", "defend"),
    ("3dof-defend", "auto", "defend"),
    ("7dof-prepare", "auto", "prepare"),
    ("7dof-counter-attack", "auto", "counter_attack"),
    ("7dof-hit", "auto", None),
    ("3dof-hit", "auto", None),
    ("tournament", "auto", None),
    ("7dof-defend", None, None),
    ("tournament", "hit", "hit"),
])
def test_only_tactic_follows_the_env_name_unless_the_version_forces_it(env_name, only_tactic, expected) -> None:
    assert hierarchical.resolve_only_tactic(only_tactic, {"env_name": env_name}) == expected
    agent = hierarchical.build_agent(_env_info(env_name), only_tactic=only_tactic)
    assert agent.strategy.only_tactic == expected
    assert hierarchical.resolve_only_tactic("auto", {}) is None  # no env name: the full machine


def test_docs_list_every_parameter_as_the_dataclasses_define_it() -> None:
    docs = (Path(__file__).resolve().parents[2] / "docs" / "agent.md").read_text()
    assert hierarchical.parameter_tables() in docs, "regenerate the tables in docs/agent.md (command in the file)"


def test_simple_agents_validate_their_params() -> None:
    from agent.simple import GoalGuardParams, build_goal_guard, build_hold_agent

    info = AirHockeyWorld("iiwa14", 1).env_info(1)
    assert build_goal_guard(info, line_x=0.75).line_x == 0.75
    assert build_goal_guard(info).line_x == GoalGuardParams().line_x
    with pytest.raises(ParamError, match=r"params\.line_x must be in \[0\.6, 1\.2\], got 2\.0"):
        build_goal_guard(info, line_x=2.0)
    with pytest.raises(ParamError, match=r"unknown parameter 'params\.lines'"):
        build_goal_guard(info, lines=1.0)
    with pytest.raises(ValueError, match=r"the hold agent takes no parameters, got \['speed'\]"):
        build_hold_agent(info, speed=1.0)


def _learned_version(tmp_path: Path, checkpoint: Path | str, listed: Path | None) -> Path:
    """A hierarchical version with a learned defend skill; ``listed`` is the file put under the sha256 check."""
    entries = f"checkpoints: [{{path: {listed}, sha256: {file_sha256(listed)}}}]\n" if listed else ""
    path = tmp_path / "learned.yaml"
    path.write_text(f"name: learned-defend\nfactory: agent.hierarchical:build_agent\n"
                    f"params: {{learned: {{defend: {{checkpoint: {checkpoint}}}}}}}\n{entries}")
    return path


@pytest.fixture(scope="module")
def tiny_defend(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return export_tiny_defend(tmp_path_factory.mktemp("learned") / "defend")[1]


def test_a_version_with_a_learned_skill_plays_the_defend_task(tmp_path, tiny_defend):
    version = load_version_file(_learned_version(tmp_path, tiny_defend, tiny_defend / "manifest.json"))
    env = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge")
    env.reset(seed=1, options={"initial_state": {"position": (0.3, 0.1), "velocity": (-1.5, 0.0, 0.0)}})
    task = env.unwrapped
    agent = build_agent(version, task.env_info())
    assert isinstance(agent.skills["defend"], LearnedSkill)
    for _ in range(10):
        command = agent.draw_action(task.last_raw_observation)
        assert command.shape == (2, 7) and np.isfinite(command).all()
        env.step(command.reshape(-1))
    assert "defend" in agent.trace and agent.skills["defend"].steps == agent.trace.count("defend")


def test_a_learned_checkpoint_relative_to_the_project_root(tmp_path, tiny_defend, monkeypatch):
    relative = Path(os.path.relpath(tiny_defend, PROJECT_ROOT))
    path = tmp_path / "v.yaml"
    path.write_text(f"name: learned-defend\nfactory: agent.hierarchical:build_agent\n"
                    f"params: {{learned: {{defend: {{checkpoint: {relative}}}}}}}\n"
                    f"checkpoints: [{{path: {relative / 'manifest.json'}, "
                    f"sha256: {file_sha256(tiny_defend / 'manifest.json')}}}]\n")
    monkeypatch.chdir(tmp_path)  # not the project root: the paths must not depend on the working directory
    version = load_version_file(path)
    version.verify_checkpoints()
    assert build_agent(version, _env_info("7dof-defend")).skills["defend"].manifest.skill == "defend"


def test_a_learned_checkpoint_must_be_under_the_sha256_check(tmp_path, tiny_defend):
    with pytest.raises(AgentVersionError, match=r"params\.learned\.defend\.checkpoint .* is not under the sha256 "
                                                 r"check: list \{path: .*defend/manifest\.json, sha256: \.\.\.\}"):
        load_version_file(_learned_version(tmp_path, tiny_defend, None))
    with pytest.raises(AgentVersionError, match="is not under the sha256 check"):
        load_version_file(_learned_version(tmp_path, tiny_defend, tiny_defend / "actor.safetensors"))


def test_a_skill_agent_plays_its_checkpoint_under_the_sha256_check(tmp_path, tiny_defend):
    """A version of agent.policy_agent:build_skill_agent names its checkpoint in params.checkpoint, which must be
    under the sha256 check like a learned skill's; it builds and plays."""
    path = tmp_path / "skill.yaml"
    text = f"name: skill-defend\nfactory: agent.policy_agent:build_skill_agent\nparams: {{checkpoint: {tiny_defend}}}\n"
    path.write_text(text)
    with pytest.raises(AgentVersionError, match=r"params\.checkpoint .* is not under the sha256 check"):
        load_version_file(path)
    manifest = tiny_defend / "manifest.json"
    path.write_text(text + f"checkpoints: [{{path: {manifest}, sha256: {file_sha256(manifest)}}}]\n")
    version = load_version_file(path)
    version.verify_checkpoints()
    agent = build_agent(version, _env_info("7dof-defend"))
    env = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    env.reset(seed=2)
    agent.reset()
    command = agent.draw_action(env.last_raw_observation)
    assert command.shape == (2, 7) and np.isfinite(command).all()


def test_altered_or_foreign_learned_checkpoints_are_refused_before_a_game(tmp_path, tiny_defend):
    checkpoint = Path(shutil.copytree(tiny_defend, tmp_path / "defend"))
    version = load_version_file(_learned_version(tmp_path, checkpoint, checkpoint / "manifest.json"))
    version.verify_checkpoints()
    weights = checkpoint / "actor.safetensors"
    weights.write_bytes(weights.read_bytes()[:-1] + b"\x00")
    with pytest.raises(AgentVersionError, match=r"agent learned-defend: learned\.defend\.checkpoint: "
                                                 r".*actor\.safetensors has sha256 .*, the manifest expects"):
        version.verify_checkpoints()
    manifest = checkpoint / "manifest.json"
    manifest.write_text(manifest.read_text().replace('"defend"', '"hit"'))
    with pytest.raises(AgentVersionError, match=r"checkpoint .*manifest\.json has sha256 .*, the version file "
                                                 r"expects"):
        version.verify_checkpoints()
    sb3_zip = tmp_path / "policy.zip"
    tiny = SAC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [4]}, buffer_size=10, device="cpu")
    tiny.save(sb3_zip)
    with pytest.raises(AgentVersionError, match=r"checkpoint .*policy\.zip is not under the sha256 check"):
        load_version_file(_learned_version(tmp_path, sb3_zip, sb3_zip))  # only a directory's manifest can be listed
    with pytest.raises(CheckpointError, match="is a zip archive"):
        hierarchical.build_agent(_env_info("7dof-defend"), learned={"defend": {"checkpoint": str(sb3_zip)}})


def test_the_scratch_version_plays_only_skills_trained_from_scratch() -> None:
    """Every learned state of the version scratch plays a plain EE-velocity checkpoint (a planar velocity, with or
    without the null-space posture targets) whose recorded training config has no warm start, residual or teacher;
    the only init_from is the counter-attack's: the best model of a from-scratch run (the defend recipe's, or the
    posture hit's; issue 30: a counter-attack started from a from-scratch skill counts, as the seed's started from
    its defend)."""
    from policies.learned import PLAIN, read_manifest

    version = registered_versions()["scratch"]
    learned = version.params["learned"]
    assert sorted(learned) == ["counter_attack", "defend", "hit", "prepare"]
    for state, entry in learned.items():
        manifest = read_manifest(PROJECT_ROOT / entry["checkpoint"])
        config = manifest.training["config"]
        action = config["action"]
        posture_size = len(action["posture_joints"]) if action["interface"] == "ee_velocity_posture" else 0
        assert action["interface"] in ("ee_velocity", "ee_velocity_posture")
        assert (manifest.skill, manifest.kind, manifest.action_dim) == (state, PLAIN, 2 + posture_size)
        assert [config.get(key) for key in ("warm_start", "residual", "teacher")] == [None] * 3
        assert config["episode"]["end_at_hit"] == (state != "defend") == (entry.get("done_rule") == "hit")
        init_from = config.get("init_from")
        if state == "counter_attack":
            assert init_from.endswith(("scratch/defend-s0/best/model.zip", "scratch/HQ-s0/best/model.zip"))
        else:
            assert init_from is None
