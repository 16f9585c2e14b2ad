"""Version files with learned and residual skills: one with a plain learned defend skill and a residual hit skill
loads, passes the checkpoint checks and plays a whole hit episode; the shipped learned-defend still plays its plain
defend checkpoint and its residual counter-attack, the shipped residual and learned-hit their residuals, and the
shipped learned a plain learned actor in each of its four skill states; the residual versions play through the
default agent's ATACOM config; a
residual without done_rule scripted, a residual as a whole-episode skill agent, an altered residual checkpoint and
an SB3 .zip are refused before a game."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from agent.hierarchical import ATACOM_OVERRIDES
from agent.versions import AgentVersionError, build_agent, file_sha256, load_version_file, resolve_participant
from control.atacom import load_atacom_config
from policies.learned import MANIFEST_FILE, LearnedSkill
from policies.residual import ResidualSkill
from tests.policies.helpers import export_tiny_defend
from tests.policies.test_residual import write_residual


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("versions")
    return {"defend": export_tiny_defend(root / "defend")[1], "hit": write_residual(root / "hit", scale=0.5)}


def _version(tmp_path: Path, learned: str, listed: list[Path], factory: str = "agent.hierarchical:build_agent",
             params: str | None = None) -> Path:
    """A version file whose params hold ``learned`` (a YAML flow mapping), the manifests of ``listed`` under the
    sha256 check."""
    entries = ", ".join(f"{{path: {d / MANIFEST_FILE}, sha256: {file_sha256(d / MANIFEST_FILE)}}}" for d in listed)
    path = tmp_path / "v.yaml"
    path.write_text(f"name: residual-hit\nfactory: {factory}\nparams: {params or f'{{learned: {learned}}}'}\n"
                    f"checkpoints: [{entries}]\n")
    return path


def test_a_version_with_learned_and_residual_skills_plays_a_hit_episode(tmp_path, checkpoints):
    learned = (f"{{defend: {{checkpoint: {checkpoints['defend']}}}, "
               f"hit: {{checkpoint: {checkpoints['hit']}, done_rule: scripted}}}}")
    version = load_version_file(_version(tmp_path, learned, [checkpoints["defend"], checkpoints["hit"]]))
    version.verify_checkpoints()
    env = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge")
    env.reset(seed=0)
    task = env.unwrapped
    agent = build_agent(version, task.env_info())
    assert type(agent.skills["defend"]) is LearnedSkill and type(agent.skills["hit"]) is ResidualSkill
    assert agent.skills["hit"].residual_scale == 0.5
    steps = 0
    while True:
        command = agent.draw_action(task.last_raw_observation)
        assert command.shape == (2, 7) and np.isfinite(command).all()
        _, _, terminated, truncated, _ = env.step(command.reshape(-1))
        steps += 1
        if terminated or truncated:
            break
    assert agent.trace[0] == "hit" and agent.skills["hit"].last_scripted_action is not None
    assert steps == len(agent.trace) and steps > 50


def test_the_shipped_learned_defend_plays_its_plain_defend_and_its_residual_counter_attack():
    version = resolve_participant("learned-defend")
    version.verify_checkpoints()
    env_info = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    agent = build_agent(version, env_info)
    assert type(agent.skills["defend"]) is LearnedSkill and agent.skills["defend"].manifest.kind == "plain"
    counter = agent.skills["counter_attack"]
    assert type(counter) is ResidualSkill and counter.manifest.skill == "counter_attack"
    # the residual corrects the block-and-shoot script, which says when it is done
    assert counter.manifest.kind == "residual" and counter.residual_scale == 0.2
    assert counter.scripted.p.mode == "block_and_shoot"


def test_the_shipped_learned_version_plays_a_plain_learned_actor_in_every_skill_state():
    version = resolve_participant("learned")
    version.verify_checkpoints()
    env_info = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    agent = build_agent(version, env_info)
    for state in ("defend", "counter_attack", "hit", "prepare"):
        skill = agent.skills[state]
        # plain actors, no residual on a script: the scripted skill only says when the state is done
        assert type(skill) is LearnedSkill and skill.manifest.kind == "plain", state
        assert skill.manifest.skill == state and skill.scripted is not None, state
    assert agent.skills["counter_attack"].scripted.p.mode == "block_and_shoot"


@pytest.mark.parametrize(("name", "residual_states"), [("residual", {"hit", "defend", "prepare"}),
                                                       ("learned-hit", {"hit", "prepare"})])
def test_the_shipped_residual_versions_play_residuals_in_their_states(name, residual_states):
    version = resolve_participant(name)
    version.verify_checkpoints()
    env_info = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    agent = build_agent(version, env_info)
    for state in residual_states:
        skill = agent.skills[state]
        assert type(skill) is ResidualSkill and skill.manifest.kind == "residual" and skill.residual_scale == 0.2
        assert skill.manifest.skill == state
    # the other states stay scripted
    for state in {"defend", "counter_attack", "hit", "prepare"} - residual_states:
        assert not isinstance(agent.skills[state], LearnedSkill), state
    assert agent.ctrl.cfg == load_atacom_config(None, **ATACOM_OVERRIDES)


def test_a_residual_without_the_scripted_done_rule_is_refused(tmp_path, checkpoints):
    version = load_version_file(_version(tmp_path, f"{{hit: {{checkpoint: {checkpoints['hit']}}}}}",
                                         [checkpoints["hit"]]))
    with pytest.raises(AgentVersionError, match=r"agent residual-hit: learned\.hit\.checkpoint: .*: a residual "
                                                 r"checkpoint plays on the state's scripted skill, which says when "
                                                 r"it is done: set done_rule: scripted"):
        version.verify_checkpoints()


def test_a_residual_cannot_be_a_whole_episode_skill_agent(tmp_path, checkpoints):
    path = _version(tmp_path, "", [checkpoints["hit"]], factory="agent.policy_agent:build_skill_agent",
                    params=f"{{checkpoint: {checkpoints['hit']}}}")
    with pytest.raises(AgentVersionError, match=r"agent residual-hit: checkpoint: .*: a residual checkpoint "
                                                 r"corrects a state's scripted skill, which a skill agent"
                                                 r" does not run"):
        load_version_file(path).verify_checkpoints()


def test_altered_residual_checkpoints_and_zips_are_refused(tmp_path, checkpoints):
    checkpoint = Path(shutil.copytree(checkpoints["hit"], tmp_path / "hit"))
    manifest = checkpoint / MANIFEST_FILE
    raw = json.loads(manifest.read_text())
    raw["observation"]["scripted_action_size"] = 6
    manifest.write_text(json.dumps(raw))
    # listed with the altered manifest's sha256: the manifest's own check refuses it
    version = load_version_file(_version(tmp_path, f"{{hit: {{checkpoint: {checkpoint}, done_rule: scripted}}}}",
                                         [checkpoint]))
    with pytest.raises(AgentVersionError, match=r"learned\.hit\.checkpoint: .*scripted_action_size of a residual "
                                                 r"checkpoint must be 7 \(the action dimension\), got 6"):
        version.verify_checkpoints()
    sb3_zip = tmp_path / "policy.zip"
    SAC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [4]}, buffer_size=10,
        device="cpu").save(sb3_zip)
    text = (f"name: zip-hit\nfactory: agent.hierarchical:build_agent\n"
            f"params: {{learned: {{hit: {{checkpoint: {sb3_zip}, done_rule: scripted}}}}}}\n"
            f"checkpoints: [{{path: {sb3_zip}, sha256: {file_sha256(sb3_zip)}}}]\n")
    (tmp_path / "zip.yaml").write_text(text)
    with pytest.raises(AgentVersionError, match=r"policy\.zip is not under the sha256 check"):
        load_version_file(tmp_path / "zip.yaml")
