"""The evaluation agent builds, from the challenge observation, the learning observation the training env gives
(same state, same vector), and sends the command the training env's ATACOM wrapper sends for the same action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

import arena.tasks  # noqa: F401  (registers the task ids)
from agent.policy_agent import PolicyAgent, build_skill_agent
from control.atacom import load_atacom_config
from control.atacom.envs import EeVelocityAction, make_atacom_env
from curricula.export import export_sac_actor
from policies.learned import CheckpointError, read_manifest
from tests.policies.test_residual import write_residual

STEPS = 40


def _actions(env: gym.Env) -> np.ndarray:
    return np.random.default_rng(4).uniform(-1.0, 1.0, size=(STEPS, env.action_space.shape[0]))


def test_learning_observation_matches_the_training_env():
    learning = make_atacom_env("defend", robot="iiwa14", observation="learning")
    challenge = make_atacom_env("defend", robot="iiwa14", observation="challenge")
    agent = PolicyAgent(lambda obs: np.zeros(7), "iiwa14", load_atacom_config())
    obs, _ = learning.reset(seed=11)
    challenge.reset(seed=11)
    agent.reset()
    for action in _actions(learning):
        mine = agent.observation(challenge.unwrapped.last_raw_observation)
        np.testing.assert_allclose(mine, obs, atol=1e-6)
        obs, *_ = learning.step(action)
        challenge.step(action)


def test_command_matches_the_atacom_wrapper():
    wrapped = make_atacom_env("defend", robot="iiwa14", observation="challenge")
    raw = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    actions = _actions(wrapped)
    step = iter(range(STEPS))
    agent = PolicyAgent(lambda obs: actions[next(step)], "iiwa14", load_atacom_config())
    wrapped.reset(seed=2)
    raw.reset(seed=2)
    agent.reset()
    for action in actions:
        wrapped.step(action)
        raw.step(agent.draw_action(raw.last_raw_observation).reshape(-1))
        np.testing.assert_array_equal(raw.last_raw_observation, wrapped.unwrapped.last_raw_observation)


def test_command_observation_matches_the_training_env():
    """With observe_command the evaluation agent appends its own controller's command observation, and it equals
    the training env's (CommandObservation) step by step, the command state included."""
    learning = make_atacom_env("defend", observe_command=True, robot="iiwa14", observation="learning")
    raw = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    actions = _actions(learning)
    seen: list[np.ndarray] = []

    def policy(obs: np.ndarray) -> np.ndarray:
        seen.append(obs)
        return actions[len(seen) - 1]

    agent = PolicyAgent(policy, "iiwa14", load_atacom_config(), observe_command=True)
    obs, _ = learning.reset(seed=5)
    raw.reset(seed=5)
    agent.reset()
    for k, action in enumerate(actions):
        raw.step(agent.draw_action(raw.last_raw_observation).reshape(-1))
        np.testing.assert_allclose(seen[k], obs, atol=1e-6)
        obs, *_ = learning.step(action)
    command = np.array([s[-21:] for s in seen])
    assert np.ptp(command[:, :7], axis=0).max() > 0.05  # the command state moved


def _plays_as_the_training_env(agent, raw, env, model, n_joints: int) -> None:
    """The skill agent on the raw task env and the SB3 model in its training env reach the same states, and the
    arm moves."""
    obs, _ = env.reset(seed=4)
    raw.reset(seed=4)
    agent.reset()
    q_start = raw.last_raw_observation[6:6 + n_joints].copy()
    for _ in range(STEPS):
        command = agent.draw_action(raw.last_raw_observation)
        obs, *_ = env.step(model.predict(obs, deterministic=True)[0])
        raw.step(command.reshape(-1))
        np.testing.assert_allclose(raw.last_raw_observation, env.unwrapped.last_raw_observation, atol=1e-4)
    assert np.abs(raw.last_raw_observation[6:6 + n_joints] - q_start).max() > 0.01  # the actor moved the arm


def test_skill_agent_plays_a_checkpoint_as_the_training_env_plays_its_model(tmp_path):
    """build_skill_agent (a version's factory) plays an exported actor whole episodes: the same states as the SB3
    model acting in the training env; a checkpoint of another robot is refused."""
    cfg = load_atacom_config(None, ee_x_upper=1.45)
    env = make_atacom_env("defend", atacom_config=cfg, observe_command=True, robot="iiwa14", observation="learning")
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16, 16]}, seed=0, device="cpu", buffer_size=10)
    path = export_sac_actor(model, tmp_path / "c", "defend", "iiwa14", cfg, {}, {}, observe_command=True)
    raw = gym.make("AirHockey/Defend-v0", robot="iiwa14", observation="challenge").unwrapped
    agent = build_skill_agent(raw.env_info(), str(path))
    _plays_as_the_training_env(agent, raw, env, model, n_joints=7)
    planar = gym.make("AirHockey/Defend-v0", robot="planar3", observation="challenge").unwrapped
    with pytest.raises(ValueError, match="made for the iiwa14, the env's robot has 3 joints"):
        build_skill_agent(planar.env_info(), str(path))


def test_skill_agent_refuses_a_residual_checkpoint(tmp_path):
    """A residual corrects a state's scripted skill, which a whole-episode skill agent does not run: refused when
    the agent is built, not at its first step."""
    path = write_residual(tmp_path / "hit")
    env_info = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped.env_info()
    with pytest.raises(CheckpointError, match=r"checkpoint .*hit is a residual skill, which corrects a state's "
                                              r"scripted skill: a skill agent plays plain checkpoints only"):
        build_skill_agent(env_info, str(path))


def test_skill_agent_plays_an_ee_velocity_checkpoint_as_the_training_env_plays_its_model(tmp_path):
    """An actor of planar EE velocities (EeVelocityAction) that observes the puck relative to the EE is exported
    with both in the manifest, and the skill agent observes and maps its action through its own controller the way
    the training env does: the same states."""
    cfg = load_atacom_config(None)
    env = EeVelocityAction(make_atacom_env("hit", atacom_config=cfg, robot="planar3", observation="learning",
                                           observe_puck_relative=True), 1.2)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16, 16]}, seed=1, device="cpu", buffer_size=10)
    with pytest.raises(CheckpointError, match=r"the ATACOM action space is Box\(-1, 1, \(3,\)\)"):
        export_sac_actor(model, tmp_path / "wrong", "hit", "planar3", cfg, {}, {}, puck_relative=True)
    with pytest.raises(CheckpointError, match=r"the learning layout of planar3 has shape \(17,\)"):
        export_sac_actor(model, tmp_path / "flat", "hit", "planar3", cfg, {}, {}, ee_speed_max=1.2)
    path = export_sac_actor(model, tmp_path / "c", "hit", "planar3", cfg, {}, {}, ee_speed_max=1.2,
                            puck_relative=True)
    manifest = read_manifest(path)
    assert (manifest.ee_speed_max, manifest.action_dim, manifest.observation.puck_relative) == (1.2, 2, True)
    raw = gym.make("AirHockey/Hit-v0", robot="planar3", observation="challenge").unwrapped
    agent = build_skill_agent(raw.env_info(), str(path))
    _plays_as_the_training_env(agent, raw, env, model, n_joints=3)


def test_skill_agent_plays_an_ee_velocity_posture_checkpoint_as_the_training_env_plays_its_model(tmp_path):
    """An actor of planar EE velocities and posture targets (EeVelocityAction with a posture) is exported with its
    posture in the manifest, and the skill agent maps its action through its own controller as the training env
    does: the same states; PolicyAgent refuses a posture without a speed."""
    from control.atacom import PostureAction

    cfg = load_atacom_config(None)
    posture = PostureAction((1, 3, 5), 0.6)
    env = EeVelocityAction(make_atacom_env("hit", atacom_config=cfg, robot="iiwa14", observation="learning"), 1.5,
                           posture)
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16, 16]}, seed=1, device="cpu", buffer_size=10)
    path = export_sac_actor(model, tmp_path / "c", "hit", "iiwa14", cfg, {}, {}, ee_speed_max=1.5, ee_posture=posture)
    manifest = read_manifest(path)
    assert (manifest.ee_speed_max, manifest.ee_posture, manifest.action_dim) == (1.5, posture, 5)
    raw = gym.make("AirHockey/Hit-v0", robot="iiwa14", observation="challenge").unwrapped
    agent = build_skill_agent(raw.env_info(), str(path))
    assert agent.ee_posture == posture
    _plays_as_the_training_env(agent, raw, env, model, n_joints=7)
    with pytest.raises(ValueError, match="ee_posture is a part of the EE-velocity action: give ee_speed_max too"):
        PolicyAgent(lambda obs: np.zeros(5), "iiwa14", cfg, ee_posture=posture)


@pytest.mark.parametrize(("factory", "checkpoint", "task", "robot"), [
    ("scratch_defend_agent", "SCRATCH_DEFEND_CHECKPOINT", "Defend", "iiwa14"),
    ("planar3_hit_agent", "PLANAR3_HIT_CHECKPOINT", "Hit", "planar3")])
def test_the_shipped_scratch_skills_were_trained_from_scratch_and_play(factory, checkpoint, task, robot):
    """The shipped skills of curricula/configs/scratch: each manifest records a training config without warm start,
    residual, init_from or teacher, and each plays its task through its EE-velocity interface inside the
    constraints."""
    import agent.policy_agent as policy_agent
    from agent.versions import resolve_path

    manifest = read_manifest(resolve_path(getattr(policy_agent, checkpoint)))
    config = manifest.training["config"]
    assert [config.get(key) for key in ("warm_start", "residual", "init_from", "teacher")] == [None] * 4
    assert manifest.ee_speed_max == config["action"]["speed_max"] and manifest.action_dim == 2
    raw = gym.make(f"AirHockey/{task}-v0", robot=robot, observation="challenge").unwrapped
    agent = getattr(policy_agent, factory)(raw.env_info())
    n = raw.robot_spec.n_joints
    raw.reset(seed=3)
    agent.reset()
    q_start = raw.last_raw_observation[6:6 + n].copy()
    for _ in range(STEPS):
        command = agent.draw_action(raw.last_raw_observation)
        assert command.shape == (2, n) and np.isfinite(command).all()
        *_, info = raw.step(command.reshape(-1))
        assert info["penalty"]["points"] == 0.0
    assert np.abs(raw.last_raw_observation[6:6 + n] - q_start).max() > 0.01


def test_a_skill_trained_to_end_at_its_hit_brakes_after_the_contact():
    """The shipped planar3 hit was trained on episodes that end at the hit (its manifest says so): its skill agent
    asks the policy until an observation shows the puck on the mallet, then brakes the arm to rest, as the training
    judged its hits; without braking the policy is asked every step."""
    from agent.policy_agent import PLANAR3_HIT_CHECKPOINT
    from agent.versions import resolve_path
    from arena.specs import CONTROL_DT
    from policies.learned import LearnedActor, read_checkpoint

    manifest, tensors = read_checkpoint(resolve_path(PLANAR3_HIT_CHECKPOINT))
    assert manifest.ends_at_hit and build_skill_agent(
        gym.make("AirHockey/Hit-v0", robot="planar3", observation="challenge").unwrapped.env_info(),
        PLANAR3_HIT_CHECKPOINT).brake_after_contact
    actor = LearnedActor(manifest, tensors)
    for brake in (True, False):
        contacts: list[bool] = []

        def policy(obs: np.ndarray, contacts: list[bool] = contacts) -> np.ndarray:
            contacts.append(bool(obs[-1] > 0.5))
            return actor(obs)

        agent = PolicyAgent(policy, "planar3", manifest.atacom_config, ee_speed_max=manifest.ee_speed_max,
                            brake_after_contact=brake)
        raw = gym.make("AirHockey/Hit-v0", robot="planar3", observation="challenge").unwrapped
        raw.reset(seed=6)
        agent.reset()
        ee = []
        for _ in range(120):
            raw.step(agent.draw_action(raw.last_raw_observation).reshape(-1))
            ee.append(agent.observer.build(raw.last_raw_observation)[1][:2])
        if brake:
            assert not any(contacts) and len(contacts) < 100  # asked until the step that saw the contact, then not
            assert np.linalg.norm(ee[-1] - ee[-2]) / CONTROL_DT < 0.05  # at rest
        else:
            assert len(contacts) == 120
