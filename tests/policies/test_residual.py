"""Residual skills: a zero residual plays exactly the script (whole hit episodes in the task env), a nonzero one
adds to the script's action with its scale and clips, its observation ends with the script's action; the manifest's
kind and scripted-action block, old manifests read as plain, and every refusal (kind mismatch, wrong block size or
scale, done rule, an SB3 .zip or a pickle)."""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from agent.hierarchical import build_agent
from control.atacom import AtacomController
from control.atacom.envs import make_atacom_env
from control.puck_filter import PuckFilter
from policies.hit import HitParams, HitSkill
from policies.learned import (
    MANIFEST_FILE,
    CheckpointError,
    LearnedSkill,
    LearnedSkillParams,
    ObservationSpec,
    read_checkpoint,
    write_checkpoint,
)
from policies.residual import ResidualSkill, build_learned_skill
from policies.skill import SkillContext
from tests.policies.helpers import EVALUATION, TRAINING, agent_atacom_config

ROOT = Path(__file__).resolve().parents[2]
#: the learning layout of the iiwa14 (25 entries), then the 7 scripted-action entries
RESIDUAL_OBSERVATION = ObservationSpec.of_layout("iiwa14", scripted_action_size=7).size


def write_residual(out_dir: Path, skill: str = "hit", scale: float = 1.0, mu_weight: np.ndarray | None = None,
                   mu_bias: np.ndarray | None = None, hidden: int | None = 16) -> Path:
    """A residual checkpoint of the agent's ATACOM config: one seeded random hidden layer of ``hidden`` units (none
    with None) and the mean layer given (zero by default: a fresh residual)."""
    rng = np.random.default_rng(3)
    tensors: dict[str, np.ndarray] = {}
    width = RESIDUAL_OBSERVATION
    if hidden is not None:
        tensors["latent.0.weight"] = rng.normal(0.0, 0.3, (hidden, width))
        tensors["latent.0.bias"] = rng.normal(0.0, 0.1, hidden)
        width = hidden
    tensors["mu.weight"] = np.zeros((7, width)) if mu_weight is None else mu_weight
    tensors["mu.bias"] = np.zeros(7) if mu_bias is None else mu_bias
    return write_checkpoint(out_dir, skill=skill, robot="iiwa14", atacom_config=agent_atacom_config(),
                            hidden_sizes=() if hidden is None else (hidden,), activation="relu", tensors=tensors,
                            training=TRAINING, evaluation=EVALUATION, residual_scale=scale)


def write_plain(out_dir: Path, skill: str = "hit") -> Path:
    """A plain checkpoint (no hidden layer, zero actor) of the agent's ATACOM config."""
    size = ObservationSpec.of_layout("iiwa14").size
    return write_checkpoint(out_dir, skill=skill, robot="iiwa14", atacom_config=agent_atacom_config(),
                            hidden_sizes=(), activation="relu",
                            tensors={"mu.weight": np.zeros((7, size)), "mu.bias": np.zeros(7)}, training=TRAINING,
                            evaluation=EVALUATION)


@pytest.fixture(scope="module")
def zero_residual(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_residual(tmp_path_factory.mktemp("residual") / "hit")


def _edit_manifest(checkpoint: Path, edit) -> None:
    path = checkpoint / MANIFEST_FILE
    raw = json.loads(path.read_text())
    edit(raw)
    path.write_text(json.dumps(raw))


def _context(obs: np.ndarray, ctrl: AtacomController, puck: PuckFilter) -> SkillContext:
    """What the hierarchical agent hands a skill (the filtered puck fed, the command state's EE)."""
    puck.update(obs[0:2])
    q, dq = ctrl.command_state
    pos, jac, _ = ctrl.rows.cartesian(q, dq)
    return SkillContext(obs=obs, puck=puck, ctrl=ctrl, q=q, dq=dq, ee=pos[0].copy(), ee_velocity=jac[0][:2] @ dq)


def _play_hit_episode(agent, seed: int) -> dict[str, list]:
    """One whole hit-task episode of ``agent`` (challenge observation, raw command): per step the command, the
    ATACOM action, the machine's state, the hit skill's done flag, the env's hit flag and end flags."""
    env = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge")
    env.reset(seed=seed)
    task = env.unwrapped
    agent.reset()
    record: dict[str, list] = {"command": [], "action": [], "state": [], "done": [], "hit": [], "end": []}
    while True:
        command = agent.draw_action(task.last_raw_observation)
        _, _, terminated, truncated, info = env.step(command.reshape(-1))
        record["command"].append(command.copy())
        record["action"].append(np.array(agent.last_action, dtype=float))
        record["state"].append(agent.strategy.state)
        record["done"].append(agent.skills["hit"].done)
        record["hit"].append(info["hit"])
        record["end"].append((terminated, truncated, info.get("is_success")))
        if terminated or truncated:
            return record


@pytest.mark.parametrize("seed", [0, 4])
def test_a_zero_residual_plays_exactly_the_script(zero_residual, seed):
    """The baseline and the baseline with a zero residual hit skill: every command and ATACOM action bitwise equal
    over a whole hit episode, the same hit step, the same done transitions and the same end."""
    env_info = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    scripted = build_agent(env_info)
    residual = build_agent(env_info, learned={"hit": {"checkpoint": str(zero_residual), "done_rule": "scripted"}})
    assert isinstance(residual.skills["hit"], ResidualSkill)
    expected, played = _play_hit_episode(scripted, seed), _play_hit_episode(residual, seed)
    assert "hit" in played["state"] and any(played["hit"])  # the residual played, and the puck was struck
    assert len(played["command"]) == len(expected["command"])
    np.testing.assert_array_equal(np.array(played["command"]), np.array(expected["command"]))
    np.testing.assert_array_equal(np.array(played["action"]), np.array(expected["action"]))
    for key in ("state", "done", "hit", "end"):
        assert played[key] == expected[key], key
    assert np.abs(residual.skills["hit"].last_scripted_action).max() > 0.0


def test_a_nonzero_residual_adds_its_scaled_action_and_clips(tmp_path):
    """A residual of tanh(0.5 a_scripted + b) (it reads the scripted block of its observation) at scale 2 on a
    hit skill: the scripted action it observes is the script's own (a twin hit skill on an identical controller),
    and the action is clip(a_scripted + 2 tanh(...)): clipped at +-1 where b = +-20 (tanh = +-1 in float32)."""
    weight = np.zeros((7, RESIDUAL_OBSERVATION))
    weight[:, -7:] = 0.5 * np.eye(7)
    bias = np.array([20.0, -20.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    path = write_residual(tmp_path / "hit", scale=2.0, mu_weight=weight, mu_bias=bias, hidden=None)
    cfg = agent_atacom_config()
    envs = [make_atacom_env("hit", atacom_config=cfg, robot="iiwa14", observation="challenge") for _ in range(2)]
    skill = ResidualSkill("hit", LearnedSkillParams(str(path), done_rule="scripted"), envs[0].controller, ROOT,
                          scripted=HitSkill(HitParams()))
    twin = HitSkill(HitParams())
    pucks = [PuckFilter(), PuckFilter()]
    for env in envs:
        env.reset(seed=2)
    contexts = [_context(env.unwrapped.last_raw_observation, env.controller, puck)
                for env, puck in zip(envs, pucks, strict=True)]
    skill.start(contexts[0])
    twin.start(contexts[1])
    corrected = 0
    for step in range(25):
        if step:
            contexts = [_context(env.unwrapped.last_raw_observation, env.controller, puck)
                        for env, puck in zip(envs, pucks, strict=True)]
        action = skill.act(contexts[0])
        script = np.clip(twin.act(contexts[1]), -1.0, 1.0)  # its projection kept, as the residual's script's is
        np.testing.assert_array_equal(skill.last_scripted_action, script)
        np.testing.assert_array_equal(skill.last_observation[-7:], script.astype(np.float32))
        residual = np.tanh(0.5 * script.astype(np.float32) + bias.astype(np.float32))
        np.testing.assert_allclose(action, np.clip(script + 2.0 * residual, -1.0, 1.0), rtol=0, atol=1e-6)
        assert action[0] == 1.0 and action[1] == -1.0
        corrected += np.abs(action[2:] - script[2:]).max() > 0.05
        for env in envs:  # both arms follow the residual's action
            env.unwrapped.step(env.action(action))
        assert skill.done == twin.done and skill.stroke_active == twin.stroke_active
    assert corrected > 0


def test_a_residual_observation_needs_the_scripted_action(zero_residual):
    cfg = agent_atacom_config()
    env = make_atacom_env("hit", atacom_config=cfg, robot="iiwa14", observation="challenge")
    env.reset(seed=1)
    skill = ResidualSkill("hit", LearnedSkillParams(str(zero_residual), done_rule="scripted"), env.controller, ROOT,
                          scripted=HitSkill(HitParams()))
    ctx = _context(env.unwrapped.last_raw_observation, env.controller, PuckFilter())
    skill.start(ctx)
    scripted = np.linspace(-1.0, 1.0, 7)
    observation = skill.observation(ctx, scripted)
    assert observation.shape == (32,) and np.array_equal(observation[-7:], scripted.astype(np.float32))
    with pytest.raises(ValueError, match="observation ends with the scripted skill's action"):
        skill.observation(ctx)


def test_the_manifest_records_the_kind_and_the_scripted_action_block(zero_residual, tmp_path):
    raw = json.loads((zero_residual / MANIFEST_FILE).read_text())
    assert raw["kind"] == "residual" and raw["residual_scale"] == 1.0
    assert raw["observation"]["scripted_action_size"] == 7 and raw["observation"]["size"] == 32
    assert len(raw["observation"]["low"]) == 24  # the scaled entries only: the scripted block is in [-1, 1]
    manifest, _ = read_checkpoint(zero_residual)
    assert (manifest.kind, manifest.residual_scale, manifest.observation.scripted_action_size) == ("residual", 1.0, 7)
    plain = json.loads((write_plain(tmp_path / "plain") / MANIFEST_FILE).read_text())
    assert plain["kind"] == "plain" and "residual_scale" not in plain
    assert plain["observation"]["scripted_action_size"] == 0 and plain["observation"]["size"] == 25


def test_a_manifest_written_before_kinds_existed_reads_as_plain(tmp_path):
    # checkpoints exported before residual skills name no kind and no scripted-action block
    directory = write_plain(tmp_path / "old", skill="defend")
    raw = json.loads((directory / MANIFEST_FILE).read_text())
    del raw["kind"], raw["observation"]["scripted_action_size"]
    (directory / MANIFEST_FILE).write_text(json.dumps(raw))
    manifest, _ = read_checkpoint(directory)
    assert (manifest.kind, manifest.residual_scale, manifest.observation.scripted_action_size) == ("plain", None, 0)
    skill = build_learned_skill("defend", LearnedSkillParams(str(directory)),
                                AtacomController("iiwa14", agent_atacom_config()), ROOT)
    assert type(skill) is LearnedSkill


@pytest.mark.parametrize(("edit", "message"), [
    (lambda m: m.update(kind="bc"), r"kind must be one of \['plain', 'residual'\], got 'bc'"),
    (lambda m: m["observation"].update(scripted_action_size=6, size=31),
     r"scripted_action_size of a residual checkpoint must be 7 \(the action dimension\), got 6"),
    (lambda m: m["observation"].pop("scripted_action_size"),
     r"scripted_action_size of a residual checkpoint must be 7 \(the action dimension\), got 0"),
    (lambda m: m.update(residual_scale=0.0), r"residual_scale of a residual checkpoint must be a number in \(0, 2"),
    (lambda m: m.update(residual_scale=2.5), r"residual_scale of a residual checkpoint must be a number in \(0, 2"),
    (lambda m: m.pop("residual_scale"), r"residual_scale of a residual checkpoint must be a number .*got None"),
    (lambda m: m.update(kind="plain"), r"residual_scale belongs to residual checkpoints; this one is 'plain'"),
    (lambda m: (m.update(kind="plain"), m.pop("residual_scale")),
     r"scripted_action_size of a plain checkpoint must be 0 \(the scripted action is not observed\), got 7"),
    (lambda m: m["observation"].update(scripted=True), r"observation has unknown keys \['scripted'\]"),
])
def test_malformed_residual_manifests_are_refused(zero_residual, tmp_path, edit, message):
    path = Path(shutil.copytree(zero_residual, tmp_path / "copy"))
    _edit_manifest(path, edit)
    with pytest.raises(CheckpointError, match=message):
        build_learned_skill("hit", LearnedSkillParams(str(path), done_rule="scripted"),
                            AtacomController("iiwa14", agent_atacom_config()), ROOT, scripted=HitSkill(HitParams()))


def test_a_checkpoint_of_the_other_kind_is_refused(zero_residual, tmp_path):
    ctrl = AtacomController("iiwa14", agent_atacom_config())
    with pytest.raises(CheckpointError, match=r"a residual checkpoint cannot be played as a plain skill \(its player "
                                              r"is policies\.residual\.ResidualSkill\)"):
        LearnedSkill("hit", LearnedSkillParams(str(zero_residual), done_rule="scripted"), ctrl, ROOT,
                     scripted=HitSkill(HitParams()))
    plain = write_plain(tmp_path / "plain")
    with pytest.raises(CheckpointError, match=r"a plain checkpoint cannot be played as a residual skill"):
        ResidualSkill("hit", LearnedSkillParams(str(plain), done_rule="scripted"), ctrl, ROOT,
                      scripted=HitSkill(HitParams()))
    assert type(build_learned_skill("hit", LearnedSkillParams(str(plain)), ctrl, ROOT)) is LearnedSkill
    with pytest.raises(CheckpointError, match=r"trained for the skill 'hit', asked to play 'defend'"):
        build_learned_skill("defend", LearnedSkillParams(str(zero_residual), done_rule="scripted"), ctrl, ROOT,
                            scripted=HitSkill(HitParams()))


def test_a_residual_needs_the_scripted_done_rule_and_its_script(zero_residual):
    ctrl = AtacomController("iiwa14", agent_atacom_config())
    with pytest.raises(ValueError, match=r"learned\.hit: .* is a residual skill, which plays on the state's scripted "
                                         r"skill and is done when that skill is: set done_rule: scripted"):
        build_learned_skill("hit", LearnedSkillParams(str(zero_residual)), ctrl, ROOT, scripted=HitSkill(HitParams()))
    with pytest.raises(ValueError, match="done_rule 'scripted' needs the state's scripted skill"):
        build_learned_skill("hit", LearnedSkillParams(str(zero_residual), done_rule="scripted"), ctrl, ROOT)


def test_zip_and_pickle_files_are_refused_as_residuals(tmp_path):
    zip_file = tmp_path / "model.zip"
    zip_file.write_bytes(b"PK\x03\x04" + bytes(60))
    pickle_file = tmp_path / "actor.pkl"
    pickle_file.write_bytes(pickle.dumps({"mu": [0.0]}))
    ctrl = AtacomController("iiwa14", agent_atacom_config())
    for path, kind in [(zip_file, "a zip archive"), (pickle_file, "a pickle file")]:
        with pytest.raises(CheckpointError, match=f"is {kind}.*a skill checkpoint is a directory"):
            build_learned_skill("hit", LearnedSkillParams(str(path), done_rule="scripted"), ctrl, ROOT,
                                scripted=HitSkill(HitParams()))
