"""Weights-only skill checkpoints: the exporter against SB3's own deterministic action, the manifest, every refusal
(an SB3 .zip, pickles, a malformed manifest, altered weights, another skill / robot / controller), observation
parity with the task env (contact flag included) and LearnedSkill's play."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC
from torch import nn

from arena.specs import CONTROL_DT
from control.atacom import AtacomController, load_atacom_config
from control.atacom.envs import EeVelocityAction, make_atacom_env
from control.puck_filter import PuckFilter
from curricula.export import export_sac_actor
from policies.defend import DefendParams, DefendSkill
from policies.learned import (
    MANIFEST_FILE,
    WEIGHTS_FILE,
    CheckpointError,
    LearnedActor,
    LearnedSkill,
    LearnedSkillParams,
    read_checkpoint,
)
from policies.skill import SkillContext
from tests.policies.helpers import (
    EVALUATION,
    TRAINING,
    agent_atacom_config,
    defend_env,
    export_tiny_defend,
    tiny_sac,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> tuple[SAC, Path]:
    return export_tiny_defend(tmp_path_factory.mktemp("checkpoints") / "defend")


@pytest.fixture(scope="module")
def controller() -> AtacomController:
    return AtacomController("iiwa14", agent_atacom_config())


def _copy(checkpoint: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(checkpoint, tmp_path / "copy"))


def _edit_manifest(checkpoint: Path, edit) -> None:
    path = checkpoint / MANIFEST_FILE
    raw = json.loads(path.read_text())
    edit(raw)
    path.write_text(json.dumps(raw))


class _MakesDirectory:
    """Unpickling this creates a directory: the proof that a refused file was never unpickled."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.mkdir, (str(self.marker),)


def _context(obs: np.ndarray, ctrl: AtacomController) -> SkillContext:
    """What the hierarchical agent hands a skill (its command state's EE from the controller's rows)."""
    q, dq = ctrl.command_state
    pos, jac, _ = ctrl.rows.cartesian(q, dq)
    return SkillContext(obs=obs, puck=PuckFilter(), ctrl=ctrl, q=q, dq=dq, ee=pos[0].copy(),
                        ee_velocity=jac[0][:2] @ dq)


@pytest.mark.parametrize(("net_arch", "activation"), [((16, 16), nn.ReLU), ((8,), nn.Tanh), ((), nn.ReLU)])
def test_exported_actor_acts_as_sb3_predict(tmp_path, net_arch, activation):
    cfg = agent_atacom_config()
    model = tiny_sac(defend_env(cfg), net_arch, activation)
    path = export_sac_actor(model, tmp_path / "ckpt", "defend", "iiwa14", cfg, TRAINING, EVALUATION)
    manifest, tensors = read_checkpoint(path)
    actor = LearnedActor(manifest, tensors)
    observations = np.random.default_rng(7).uniform(-1.0, 1.0, (50, manifest.observation.size)).astype(np.float32)
    expected, _ = model.predict(observations, deterministic=True)
    actions = np.array([actor(obs) for obs in observations])
    assert np.abs(actions - expected).max() <= 1e-6
    assert manifest.hidden_sizes == net_arch
    assert manifest.activation == {nn.ReLU: "relu", nn.Tanh: "tanh"}[activation]


def test_manifest_records_what_the_actor_was_trained_with(exported):
    _, path = exported
    manifest, tensors = read_checkpoint(path)
    raw = json.loads((path / MANIFEST_FILE).read_text())
    assert raw["format"] == "airhockey-skill-checkpoint" and raw["format_version"] == 1
    assert (manifest.skill, manifest.robot, manifest.action_dim) == ("defend", "iiwa14", 7)
    assert manifest.atacom_config == agent_atacom_config() and manifest.atacom_config.ee_x_upper == 1.45
    assert raw["network"] == {"hidden_sizes": [16, 16], "activation": "relu", "squashing": "tanh"}
    assert raw["observation"]["size"] == 25 and raw["observation"]["observe_weights"] is False
    assert raw["observation"]["low"][:4] == [0.5, -0.56, -5.0, -5.0]
    assert raw["training"] == TRAINING and raw["evaluation"] == EVALUATION
    assert raw["weights"] == {"file": WEIGHTS_FILE,
                              "sha256": hashlib.sha256((path / WEIGHTS_FILE).read_bytes()).hexdigest()}
    assert {name: t.shape for name, t in tensors.items()} == {
        "latent.0.weight": (16, 25), "latent.0.bias": (16,), "latent.1.weight": (16, 16), "latent.1.bias": (16,),
        "mu.weight": (7, 16), "mu.bias": (7,)}


def test_a_manifest_older_than_a_later_atacom_setting_reads_as_trained_at_its_default(exported, tmp_path):
    """The shipped manifests predate posture_scaling: without the key they read at its default (how they were
    trained); with a value, that value."""
    path = _copy(exported[1], tmp_path)
    _edit_manifest(path, lambda m: m["atacom_config"].pop("posture_scaling"))
    assert read_checkpoint(path)[0].atacom_config == agent_atacom_config()
    _edit_manifest(path, lambda m: m["atacom_config"].update(posture_scaling=True))
    assert read_checkpoint(path)[0].atacom_config.posture_scaling is True


class _WeightsObservingEnv(gym.Env):
    """Only the spaces of a defend env trained with observe_weights (two coefficients observed): SAC is built on
    them, never run."""

    observation_space = gym.spaces.Box(-1.0, 1.0, shape=(27,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(7,), dtype=np.float32)


def test_observed_weights_are_part_of_the_observation(tmp_path):
    cfg = agent_atacom_config()
    model = tiny_sac(_WeightsObservingEnv())
    weights = {"outcome": 0.8, "conceded": 0.6}
    path = export_sac_actor(model, tmp_path / "w", "defend", "iiwa14", cfg, TRAINING, EVALUATION, weights)
    manifest, _ = read_checkpoint(path)
    assert manifest.observation.weight_names == ("outcome", "conceded")
    ctrl = AtacomController("iiwa14", cfg)
    skill = LearnedSkill("defend", LearnedSkillParams(str(path)), ctrl, ROOT)
    obs = np.zeros(20)
    obs[0:2], obs[6:13] = (1.0, 0.0), (0.0, 0.7, 0.0, -1.4, 0.0, 1.0, 0.0)
    observation = skill.observation(_context(obs, ctrl))
    assert observation.shape == (27,) and list(observation[24:27]) == [np.float32(0.8), np.float32(0.6), 0.0]
    with pytest.raises(CheckpointError, match=r"the model observes .* shape \(25,\)"):
        export_sac_actor(model, tmp_path / "x", "defend", "iiwa14", cfg, TRAINING, EVALUATION)


def _spoil_json(path: Path) -> None:
    (path / MANIFEST_FILE).write_text('{"format": "airhockey-skill-checkpoint", ')


def _spoil_weights(path: Path) -> None:
    data = bytearray((path / WEIGHTS_FILE).read_bytes())
    data[-1] ^= 0x01
    (path / WEIGHTS_FILE).write_bytes(bytes(data))


@pytest.mark.parametrize(("spoil", "message"), [
    (_spoil_json, r"malformed manifest \(not JSON"),
    (lambda p: _edit_manifest(p, lambda m: m.pop("robot")), r"the manifest lacks \['robot'\]"),
    (lambda p: _edit_manifest(p, lambda m: m.update(author="x")), r"unknown keys \['author'\]"),
    (lambda p: _edit_manifest(p, lambda m: m.update(format="sb3")), r"format must be 'airhockey-skill-checkpoint'"),
    (lambda p: _edit_manifest(p, lambda m: m.update(format_version=2)), r"format_version must be 1, got 2"),
    (lambda p: _edit_manifest(p, lambda m: m["atacom_config"].update(acc_scale=2.0)),
     r"atacom_config.*acc_scale must be in .*, got 2\.0"),
    (lambda p: _edit_manifest(p, lambda m: m["atacom_config"].pop("level")), r"atacom_config lacks \['level'\]"),
    (lambda p: _edit_manifest(p, lambda m: m["network"].update(activation="gelu")), r"network\.activation must be"),
    (lambda p: _edit_manifest(p, lambda m: m["network"].update(hidden_sizes=[16, 8])),
     r"tensor latent\.1\.weight is float32\[16, 16\], the manifest's network needs float32\[8, 16\]"),
    (lambda p: _edit_manifest(p, lambda m: m["observation"].update(low=[0.0])),
     r"observation\.low must be a list of 24"),
    (lambda p: _edit_manifest(p, lambda m: m["weights"].update(file="../actor.pkl")), r"weights\.file must be"),
    (_spoil_weights, r"actor\.safetensors has sha256 [0-9a-f]{12}\.\.\., the manifest expects"),
    (lambda p: (p / WEIGHTS_FILE).unlink(), r"lacks actor\.safetensors"),
    (lambda p: shutil.rmtree(p), r"not found"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "joint_torque"})),
     r"action\.interface must be one of \['atacom', 'ee_velocity', 'ee_velocity_posture'\]"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity", "speed_max": 1.5,
                                                            "posture_range": 0.6})),
     r"action\.posture_range belongs to the ee_velocity_posture interface, not 'ee_velocity'"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "atacom", "posture_joints": [1]})),
     r"action\.posture_joints belongs to the ee_velocity_posture interface, not 'atacom'"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity_posture", "speed_max": 1.5,
                                                            "posture_range": 0.6})),
     r"an ee_velocity_posture action lacks action\.posture_joints"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity_posture", "speed_max": 1.5,
                                                            "posture_joints": [1, 7], "posture_range": 0.6})),
     r"action\.posture_joints must list distinct joints of the iiwa14 \(0-based, below 7\), got \[1, 7\]"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity_posture", "speed_max": 1.5,
                                                            "posture_joints": [3, 3], "posture_range": 0.6})),
     r"action\.posture_joints must list distinct joints"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity_posture", "speed_max": 1.5,
                                                            "posture_joints": [1, 3, 5], "posture_range": 0})),
     r"action\.posture_range must be a finite number > 0, got 0"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity_posture", "speed_max": 1.5,
                                                            "posture_joints": [1, 3, 5], "posture_range": 0.6})),
     r"an ee_velocity_posture actor is plain with action_dim 5, got plain with action_dim 7"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity", "speed_max": 9.0})),
     r"action\.speed_max must be a number in \(0, 5\.0\]"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "ee_velocity", "speed_max": 1.5})),
     r"an ee_velocity actor is plain with action_dim 2, got plain with action_dim 7"),
    (lambda p: _edit_manifest(p, lambda m: m.update(action={"interface": "atacom", "speed_max": 1.5})),
     r"action\.speed_max belongs to the ee_velocity interface"),
])
def test_malformed_or_altered_checkpoints_are_refused(exported, controller, tmp_path, spoil, message):
    path = _copy(exported[1], tmp_path)
    spoil(path)
    with pytest.raises(CheckpointError, match=message):
        LearnedSkill("defend", LearnedSkillParams(str(path)), controller, ROOT)


def test_an_ee_velocity_skill_plays_its_actor_through_the_agents_controller(tmp_path):
    """A learned skill of EE velocities hands the agent's controller the projection of its actor's velocity; the
    ATACOM interface named explicitly reads as the default one."""
    env = EeVelocityAction(make_atacom_env("defend", atacom_config=agent_atacom_config(), robot="iiwa14",
                                           observation="learning"), 1.5)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu", buffer_size=10)
    path = export_sac_actor(model, tmp_path / "ee", "defend", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                            ee_speed_max=1.5)
    ctrl = AtacomController("iiwa14", agent_atacom_config())
    skill = LearnedSkill("defend", LearnedSkillParams(str(path)), ctrl, ROOT)
    obs, _ = env.reset(seed=3)
    q, dq = env.unwrapped.joint_state()
    ctrl.reset(q, dq)
    skill.start(_context(env.unwrapped.last_raw_observation, ctrl))
    action = skill.act(_context(env.unwrapped.last_raw_observation, ctrl))
    expected = model.predict(obs, deterministic=True)[0]
    reference = AtacomController("iiwa14", agent_atacom_config())
    reference.reset(q, dq)
    np.testing.assert_allclose(action, reference.ee_velocity_action(expected, 1.5), atol=1e-5)
    assert action.shape == (ctrl.action_dim,)
    plain = _copy(path, tmp_path)
    _edit_manifest(plain, lambda m: m.update(action={"interface": "atacom"}))
    with pytest.raises(CheckpointError, match="action dimension 2, the controller's is 7"):
        LearnedSkill("defend", LearnedSkillParams(str(plain)), ctrl, ROOT)


def test_an_ee_velocity_posture_skill_round_trips_and_plays_through_the_agents_controller(tmp_path):
    """A freshly built actor of the ee_velocity_posture interface exports with its speed and posture in the
    manifest and reads back; its learned skill hands the agent's controller the projection of its velocity and
    posture target, and a few real env steps of it send finite (2, 7) commands inside the constraints."""
    from control.atacom import PostureAction

    posture = PostureAction((1, 3, 5), 0.6)
    env = EeVelocityAction(make_atacom_env("defend", atacom_config=agent_atacom_config(), robot="iiwa14",
                                           observation="learning"), 1.5, posture)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu", buffer_size=10)
    with pytest.raises(CheckpointError, match=r"the EE-velocity action space is Box\(-1, 1, \(2,\)\)"):
        export_sac_actor(model, tmp_path / "flat", "defend", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                         ee_speed_max=1.5)
    path = export_sac_actor(model, tmp_path / "ee", "defend", "iiwa14", agent_atacom_config(), TRAINING, EVALUATION,
                            ee_speed_max=1.5, ee_posture=posture)
    manifest, tensors = read_checkpoint(path)
    assert (manifest.ee_speed_max, manifest.ee_posture, manifest.action_dim) == (1.5, posture, 5)
    assert json.loads((path / MANIFEST_FILE).read_text())["action"] == {
        "interface": "ee_velocity_posture", "speed_max": 1.5, "posture_joints": [1, 3, 5], "posture_range": 0.6}
    assert tensors["mu.bias"].shape == (5,)
    ctrl = AtacomController("iiwa14", agent_atacom_config())
    skill = LearnedSkill("defend", LearnedSkillParams(str(path)), ctrl, ROOT)
    obs, _ = env.reset(seed=3)
    task = env.unwrapped
    q, dq = task.joint_state()
    ctrl.reset(q, dq)
    skill.start(_context(task.last_raw_observation, ctrl))
    reference = AtacomController("iiwa14", agent_atacom_config())
    reference.reset(q, dq)
    action = skill.act(_context(task.last_raw_observation, ctrl))
    expected = model.predict(obs, deterministic=True)[0]
    np.testing.assert_allclose(action, reference.ee_velocity_posture_action(expected, 1.5, (1, 3, 5), 0.6),
                               atol=1e-5)
    assert not np.allclose(action, reference.ee_velocity_action(expected[:2], 1.5), atol=1e-5)
    for _ in range(10):
        command = ctrl.step(action, *task.joint_state())
        assert command.shape == (2, 7) and np.isfinite(command).all()
        *_, info = task.step(command.reshape(-1))
        assert info["penalty"]["points"] == 0.0
        action = skill.act(_context(task.last_raw_observation, ctrl))
        assert action.shape == (ctrl.action_dim,) and np.isfinite(action).all()


def test_zip_and_pickle_files_are_refused_without_being_run(exported, controller, tmp_path):
    model, checkpoint = exported
    marker = tmp_path / "unpickled"
    sb3_zip = tmp_path / "model.zip"
    model.save(sb3_zip)
    torch_file = tmp_path / "actor.pt"
    torch.save(_MakesDirectory(marker), torch_file)
    pickle_file = tmp_path / "actor.pkl"
    pickle_file.write_bytes(pickle.dumps(_MakesDirectory(marker)))
    for path, kind in [(sb3_zip, "a zip archive"), (torch_file, "a zip archive"), (pickle_file, "a pickle file")]:
        with pytest.raises(CheckpointError, match=f"is {kind}.*a skill checkpoint is a directory"):
            LearnedSkill("defend", LearnedSkillParams(str(path)), controller, ROOT)
    # a pickle in place of the weights, with the manifest's sha256 made to match it
    disguised = _copy(checkpoint, tmp_path)
    (disguised / WEIGHTS_FILE).write_bytes(pickle_file.read_bytes())
    digest = hashlib.sha256(pickle_file.read_bytes()).hexdigest()
    _edit_manifest(disguised, lambda m: m["weights"].update(sha256=digest))
    with pytest.raises(CheckpointError, match="not a safetensors file"):
        LearnedSkill("defend", LearnedSkillParams(str(disguised)), controller, ROOT)
    assert not marker.exists()


@pytest.mark.parametrize(("skill", "config", "spoil", "message"), [
    ("hit", {}, None, r"trained for the skill 'defend', asked to play 'hit'"),
    ("defend", {"ee_x_upper": 1.3}, None,
     r"another ATACOM config \(ee_x_upper: 1\.45 \(checkpoint\) vs 1\.3 \(agent\)"),
    ("defend", {"height_mode": "equality"}, None, r"action dimension 7, the controller's is 6"),
    ("defend", {}, lambda m: m.update(robot="planar3"),
     r"trained for the robot 'planar3', the agent's robot is 'iiwa14'"),
    ("defend", {}, lambda m: m["observation"]["high"].__setitem__(0, 2.4),
     r"observation scaling \(low/high\) differs"),
])
def test_checkpoints_made_for_another_use_are_refused(exported, tmp_path, skill, config, spoil, message):
    path = _copy(exported[1], tmp_path)
    if spoil is not None:
        _edit_manifest(path, spoil)
    values = {**dataclasses.asdict(agent_atacom_config()), **config}
    ctrl = AtacomController("iiwa14", load_atacom_config(None, **values))
    with pytest.raises(CheckpointError, match=message):
        LearnedSkill(skill, LearnedSkillParams(str(path)), ctrl, ROOT)


def test_relative_checkpoints_are_resolved_from_the_given_root(exported, controller):
    _, path = exported
    skill = LearnedSkill("defend", LearnedSkillParams(path.name), controller, path.parent)
    assert skill.manifest.skill == "defend"


def test_observation_parity_with_the_task_env(exported):
    """The env's learning vector and the skill's for the same state are equal, along a closed-loop episode in which
    the skill's actions move the arm and the puck runs into the mallet (contact flag 1 at step 4, 0 before)."""
    cfg = agent_atacom_config()
    env = defend_env(cfg)
    skill = LearnedSkill("defend", LearnedSkillParams(str(exported[1])), env.controller, ROOT)
    obs, _ = env.reset(seed=0, options={"initial_state": {"position": (-0.72, 0.0), "velocity": (-1.0, 0.0, 0.0)}})
    task = env.unwrapped
    skill.start(_context(task.last_raw_observation, env.controller))
    env_vectors, skill_vectors = [], []
    for _ in range(12):
        ctx = _context(task.last_raw_observation, env.controller)
        env_vectors.append(obs)
        skill_vectors.append(skill.observation(ctx))
        obs, *_ = env.step(skill.act(ctx))
    env_vectors, skill_vectors = np.array(env_vectors), np.array(skill_vectors)
    assert np.abs(env_vectors[1:, 21:24]).max() > 0.01  # the EE moves: the finite difference is compared
    np.testing.assert_array_equal(skill_vectors[:, :-1], env_vectors[:, :-1])
    assert list(env_vectors[[0, 1, 2, 4], -1]) == [0.0, 0.0, 0.0, 1.0]
    np.testing.assert_array_equal(skill_vectors[[0, 1, 2, 4]], env_vectors[[0, 1, 2, 4]])


def test_command_observation_parity_with_the_training_env(tmp_path):
    """A checkpoint trained with observe_command: the skill appends the agent's controller's command observation,
    equal to the training env's along a closed-loop episode; a manifest with another command size is refused."""
    cfg = agent_atacom_config()
    env = make_atacom_env("defend", atacom_config=cfg, observe_command=True, robot="iiwa14")
    model = tiny_sac(env)
    path = export_sac_actor(model, tmp_path / "c", "defend", "iiwa14", cfg, TRAINING, EVALUATION,
                            observe_command=True)
    controller = env.get_wrapper_attr("controller")
    skill = LearnedSkill("defend", LearnedSkillParams(str(path)), controller, ROOT)
    assert skill.manifest.observation.command_size == 21 and skill.manifest.observation.size == 46
    obs, _ = env.reset(seed=3)
    task = env.unwrapped
    skill.start(_context(task.last_raw_observation, controller))
    env_vectors, skill_vectors = [], []
    for _ in range(10):
        ctx = _context(task.last_raw_observation, controller)
        env_vectors.append(obs)
        skill_vectors.append(skill.observation(ctx))
        action = skill.act(ctx)
        np.testing.assert_allclose(action, model.predict(obs, deterministic=True)[0], atol=1e-5)
        obs, *_ = env.step(action)
    env_vectors, skill_vectors = np.array(env_vectors), np.array(skill_vectors)
    assert np.ptp(env_vectors[:, 25:32], axis=0).max() > 0.01  # the command state moves
    np.testing.assert_array_equal(skill_vectors[:, 25:], env_vectors[:, 25:])
    np.testing.assert_array_equal(skill_vectors[:, :24], env_vectors[:, :24])
    spoiled = _copy(path, tmp_path)
    _edit_manifest(spoiled, lambda m: m["observation"].update(command_size=14, size=39))
    with pytest.raises(CheckpointError, match=r"command_size must be 0 or 21 \(2 x joints \+ action dimension\), "
                                              r"got 14"):
        LearnedSkill("defend", LearnedSkillParams(str(spoiled)), controller, ROOT)


def test_a_scripted_done_rule_ends_the_skill_with_its_script_and_leaves_the_commands_alone(exported):
    """done_rule scripted: done and stroke_active are the scripted skill's (here its 0.1 s time limit), and running
    the script alongside changes no command (its projection is forgotten)."""
    cfg = agent_atacom_config()
    envs = [defend_env(cfg), defend_env(cfg)]
    ruled = LearnedSkill("defend", LearnedSkillParams(str(exported[1]), done_rule="scripted"), envs[0].controller,
                         ROOT, scripted=DefendSkill(DefendParams(max_time=0.1)))
    plain = LearnedSkill("defend", LearnedSkillParams(str(exported[1])), envs[1].controller, ROOT)
    for env, skill in zip(envs, (ruled, plain), strict=True):
        env.reset(seed=6)
        skill.start(_context(env.unwrapped.last_raw_observation, env.controller))
    done_steps = []
    for step in range(10):
        commands = []
        for env, skill in zip(envs, (ruled, plain), strict=True):
            action = skill.act(_context(env.unwrapped.last_raw_observation, env.controller))
            commands.append(env.action(action))
            env.unwrapped.step(commands[-1])
        np.testing.assert_array_equal(commands[0], commands[1])
        assert ruled.done == ruled.scripted.done and ruled.stroke_active == (not ruled.done)
        assert not plain.done and not plain.stroke_active
        if ruled.done:
            done_steps.append(step)
    assert done_steps and done_steps[0] == 5
    with pytest.raises(ValueError, match="done_rule 'scripted' needs the state's scripted skill"):
        LearnedSkill("defend", LearnedSkillParams(str(exported[1]), done_rule="scripted"), envs[0].controller, ROOT)


def test_a_held_skill_keeps_its_state_until_its_done_rule_says(exported):
    """hold: the skill's stroke lasts until it is done (here after done_after 0.1 s), so the machine cannot leave
    the state before; without hold a plain skill never holds it."""
    cfg = agent_atacom_config()
    env = defend_env(cfg)
    held = LearnedSkill("defend", LearnedSkillParams(str(exported[1]), done_after=0.1, hold=True), env.controller,
                        ROOT)
    env.reset(seed=6)
    held.start(_context(env.unwrapped.last_raw_observation, env.controller))
    strokes = []
    for _ in range(8):
        env.unwrapped.step(env.action(held.act(_context(env.unwrapped.last_raw_observation, env.controller))))
        strokes.append((held.stroke_active, held.done))
    assert strokes == [(True, False)] * 4 + [(False, True)] * 4
    assert not LearnedSkill("defend", LearnedSkillParams(str(exported[1])), env.controller, ROOT).stroke_active


def test_a_hit_done_rule_ends_the_skill_at_the_first_observed_contact():
    """done_rule hit (a skill trained on episodes that end at its hit): the shipped planar3 hit, played as a
    state's skill, is not done before its observation shows the puck on the mallet, and done from that step."""
    path = "policies/checkpoints/scratch/hit_planar3"
    cfg = read_checkpoint(ROOT / path)[0].atacom_config
    env = make_atacom_env("hit", atacom_config=cfg, robot="planar3")
    controller = env.get_wrapper_attr("controller")
    skill = LearnedSkill("hit", LearnedSkillParams(path, done_after=10.0, done_rule="hit"), controller, ROOT)
    env.reset(seed=6)
    task = env.unwrapped
    skill.start(_context(task.last_raw_observation, controller))
    contact_seen = False
    for _ in range(150):
        ctx = _context(task.last_raw_observation, controller)
        contact_seen |= bool(skill.observation(ctx)[-1] > 0.5)
        action = skill.act(ctx)
        assert skill.done == contact_seen
        if skill.done:
            break
        env.step(action)
    assert skill.done and skill.elapsed < 2.0


def test_the_first_step_velocity_is_the_observed_joint_velocity_mapped_by_the_jacobian(exported, controller):
    skill = LearnedSkill("defend", LearnedSkillParams(str(exported[1])), controller, ROOT)
    obs = np.zeros(20)
    obs[0:2] = (1.5, 0.3)
    obs[6:13] = (0.0, 0.7, 0.0, -1.4, 0.0, 1.0, 0.0)
    obs[13:20] = (0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ctx = _context(obs, controller)
    skill.start(ctx)
    first = skill.observation(ctx)
    # joint 1 turns the arm about the vertical axis: the EE moves across the table (y), not along x or z
    low, high = skill.observer.layout.low[21:24], skill.observer.layout.high[21:24]
    ee_velocity = low + (first[21:24] + 1.0) / 2.0 * (high - low)
    assert ee_velocity[1] > 0.1 and abs(ee_velocity[0]) < 1e-6 and abs(ee_velocity[2]) < 1e-6
    skill.act(ctx)
    # the same observation again: the finite difference of an unchanged EE is zero
    assert np.array_equal(skill.observation(ctx)[21:24], np.zeros(3, dtype=np.float32))


def test_learned_skill_acts_with_its_actor_and_reports_done_after(exported, controller):
    model, path = exported
    skill = LearnedSkill("defend", LearnedSkillParams(str(path), done_after=3 * CONTROL_DT), controller, ROOT)
    obs = np.zeros(20)
    obs[0:2], obs[6:13] = (1.2, -0.1), (0.0, 0.7, 0.0, -1.4, 0.0, 1.0, 0.0)
    ctx = _context(obs, controller)
    skill.start(ctx)
    for step in range(3):
        assert not skill.done, step
        expected, _ = model.predict(skill.observation(ctx), deterministic=True)
        np.testing.assert_allclose(skill.act(ctx), expected, rtol=0, atol=1e-6)
    assert skill.done
    skill.start(ctx)
    assert not skill.done and skill.steps == 0


def test_export_refuses_models_the_format_cannot_express(tmp_path):
    cfg = agent_atacom_config()
    with pytest.raises(CheckpointError, match="uses gSDE"):
        sde = SAC("MlpPolicy", defend_env(cfg), use_sde=True, policy_kwargs={"net_arch": [8]}, buffer_size=10,
                  device="cpu")
        export_sac_actor(sde, tmp_path / "a", "defend", "iiwa14", cfg, TRAINING, EVALUATION)
    pendulum = SAC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [8]}, buffer_size=10,
                   device="cpu")
    with pytest.raises(CheckpointError, match=r"the model observes Box.*the learning layout of iiwa14 has shape"):
        export_sac_actor(pendulum, tmp_path / "b", "defend", "iiwa14", cfg, TRAINING, EVALUATION)
    with pytest.raises(CheckpointError, match="JSON-serialisable"):
        export_sac_actor(tiny_sac(defend_env(cfg)), tmp_path / "c", "defend", "iiwa14", cfg,
                         {"net": nn.ReLU}, EVALUATION)
    assert not (tmp_path / "c").exists()


def test_playing_scripted_or_learned_skills_imports_neither_torch_nor_sb3(exported):
    code = ("import sys; from agent.hierarchical import build_agent; "
            "from agent.versions import build_agent as build_version, resolve_participant; "
            "from arena.world import AirHockeyWorld; world = AirHockeyWorld('iiwa14', 1); "
            "build_version(resolve_participant('baseline'), world.env_info(1)); "
            f"agent = build_agent(world.env_info(1), only_tactic='defend', "
            f"learned={{'defend': {{'checkpoint': {str(exported[1])!r}}}}}); "
            "world.reset(puck_position=(-0.2, 0.0), puck_velocity=(-1.5, 0.0, 0.0)); "
            "[world.step([agent.draw_action(world.observe(1))]) for _ in range(10)]; "
            "print(agent.skills['defend'].steps > 0, sorted(m for m in ('torch', 'stable_baselines3') "
            "if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60,
                            check=True)
    assert result.stdout.strip() == "True []"
