"""Training config validation: every error names the key; the shipped configs load."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.hierarchical import ATACOM_OVERRIDES, build_agent
from agent.versions import resolve_participant
from arena.world import AirHockeyWorld
from control.atacom import load_atacom_config
from curricula.config import ConfigError, config_from_mapping, load_config

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "curricula" / "configs"
SCHEDULE = {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 100}]}
MINIMAL = {"skill": "defend", "total_steps": 100, "schedule": SCHEDULE}


def test_minimal_config_takes_the_defaults():
    config = config_from_mapping(MINIMAL)
    assert (config.robot, config.n_envs, config.vec_env, config.torch_threads) == ("iiwa14", 1, "dummy", 1)
    assert config.reward_scale == 1.0 and config.curriculum_update_steps == 1000
    assert config.evaluation.episodes == 100 and config.checkpoint.replay_buffer is True
    assert config.schedule.total_steps == 100 and config.init_from is None


def test_atacom_defaults_to_the_agents_controller_and_overrides_update_it():
    # no atacom key: the default agent's ATACOM config, so a skill trained from it loads in the default agent
    config = config_from_mapping(MINIMAL)
    agent = build_agent(AirHockeyWorld("iiwa14", 2, seed=0).env_info(1))
    assert config.atacom == agent.ctrl.cfg
    assert config.atacom_overrides == dict(ATACOM_OVERRIDES)
    # a key overrides the agent's value and keeps its other ones (not the shipped control defaults)
    stiffer = config_from_mapping({**MINIMAL, "atacom": {"zeta_ee": 30.0}})
    assert stiffer.atacom_overrides == {**ATACOM_OVERRIDES, "zeta_ee": 30.0}
    assert stiffer.atacom == load_atacom_config(None, ee_x_upper=ATACOM_OVERRIDES["ee_x_upper"], zeta_ee=30.0)
    assert stiffer.atacom != config.atacom


@pytest.mark.parametrize(("change", "message"), [
    ({"skil": "defend"}, "unknown config key 'skil'"),
    ({"skill": "juggle"}, "skill must be one of"),
    ({"robot": "ur5"}, "robot must be one of"),
    ({"algorithm": "PPO"}, "algorithm must be one of"),
    ({"total_steps": 0}, "total_steps 0 trains nothing"),
    ({"total_steps": True}, "total_steps must be an integer >= 0"),
    ({"n_envs": 2.5}, "n_envs must be a positive integer"),
    ({"vec_env": "ray"}, "vec_env must be one of"),
    ({"reward_scale": 0}, "reward_scale must be a number > 0"),
    ({"constraint_weight": -1}, "constraint_weight must be a number >= 0"),
    ({"algorithm_kwargs": {"batchsize": 64}}, "unknown algorithm_kwargs key 'batchsize'"),
    ({"algorithm_kwargs": {"seed": 3}}, "algorithm_kwargs.seed is set by the trainer"),
    ({"algorithm_kwargs": {"policy_kwargs": {"net_arch": [64, 0]}}}, "net_arch must be a list of positive"),
    ({"env": {"robot": "planar3"}}, "env.robot is set by the trainer"),
    ({"env": {"task_ranges": {}}}, "env.task_ranges is set by the trainer"),
    ({"atacom": {"acc_scal": 0.5}}, "atacom:"),
    ({"evaluation": {"episode": 10}}, "unknown key evaluation.episode"),
    ({"evaluation": {"episodes": 0}}, "evaluation.episodes must be a positive integer"),
    ({"evaluation": {"realism": "stormy"}}, "evaluation.realism must be one of"),
    ({"checkpoint": {"replay_buffer": "yes"}}, "checkpoint.replay_buffer must be true or false"),
    ({"schedule": {"classes": {"hard": {}}, "phases": [{"hold": "easy", "steps": 10}]}},
     "schedule: phase 0: unknown task class 'easy'"),
    ({"schedule": "no-such-schedule.yaml"}, "schedule: cannot read"),
    ({"init_from": 3}, "init_from must be a path"),
    ({"warm_start": {"agent": "baseline", "epoch": 3}}, "unknown key warm_start.epoch"),
    ({"warm_start": {"learning_rate": 0}}, "warm_start.learning_rate must be a number > 0"),
    ({"warm_start": {"dagger_iterations": -1}}, r"warm_start\.dagger_iterations must be an integer >= 0"),
    ({"warm_start": {"keep": "first"}}, r"warm_start\.keep must be one of last, best, got 'first'"),
    ({"observe_command": "yes"}, "observe_command must be true or false"),
    ({"warm_start": {"realisms": ["ideal", "stormy"]}}, r"warm_start\.realisms must be a list of realism profiles"),
    ({"machine_state": "attack"}, "machine_state must be null or one of"),
    ({"action": {"interface": "joint_torque"}},
     r"action\.interface must be one of \('atacom', 'ee_velocity', 'ee_velocity_posture'\)"),
    ({"action": {"interface": "ee_velocity_posture", "posture_joints": [1, 7]}},
     r"action\.posture_joints: 7 is not a joint of the iiwa14 \(0-based indices 0 to 6\)"),
    ({"action": {"interface": "ee_velocity_posture", "posture_joints": [-1]}},
     r"action\.posture_joints: -1 is not a joint of the iiwa14"),
    ({"action": {"interface": "ee_velocity_posture", "posture_joints": [3, 1, 3]}},
     r"action\.posture_joints must name each joint once, got \[3, 1, 3\]"),
    ({"action": {"interface": "ee_velocity_posture", "posture_joints": []}},
     r"action\.posture_joints must be a non-empty list"),
    ({"action": {"interface": "ee_velocity_posture", "posture_joints": 3}},
     r"action\.posture_joints must be a non-empty list"),
    ({"action": {"interface": "ee_velocity_posture", "posture_range": 0}},
     r"action\.posture_range must be a number > 0, got 0"),
    ({"action": {"interface": "ee_velocity_posture", "posture_range": -0.6}},
     r"action\.posture_range must be a number > 0"),
    ({"action": {"interface": "ee_velocity_posture", "posture_range": float("inf")}},
     r"action\.posture_range must be a finite number > 0"),
    ({"action": {"interface": "ee_velocity", "posture_range": 0.6}},
     r"action\.posture_range belongs to the ee_velocity_posture interface, not 'ee_velocity'"),
    ({"action": {"posture_joints": [1]}},
     r"action\.posture_joints belongs to the ee_velocity_posture interface, not 'atacom'"),
    ({"action": {"interface": "ee_velocity_posture"}, "robot": "planar3"},
     r"action\.posture_joints: 3 is not a joint of the planar3"),
    ({"action": {"interface": "ee_velocity_posture"}, "observe_command": True},
     "ee_velocity_posture with observe_command"),
    ({"action": {"interface": "ee_velocity_posture"}, "warm_start": {}},
     "ee_velocity_posture' with warm_start: the scripted agent"),
    ({"action": {"speed_max": 0}}, r"action\.speed_max must be a number > 0"),
    ({"action": {"interface": "ee_velocity"}, "warm_start": {}}, "ee_velocity' with warm_start: the scripted agent"),
    ({"action": {"interface": "ee_velocity"}, "observe_command": True}, "ee_velocity with observe_command"),
    ({"episode": {"end_at": True}}, "unknown key episode.end_at"),
    ({"episode": {"judge_steps": 0}}, r"episode\.judge_steps must be a positive integer"),
    ({"reward_weights": {"goal": 1.0}}, r"reward_weights: unknown reward feature\(s\) \['goal'\]"),
    ({"reward_weights": {"defend_hit": -1.0}}, "reward_weights: weight of 'defend_hit' must be finite and >= 0"),
    ({"reward_weights": [1, 2]}, "reward_weights must be a mapping"),
])
def test_bad_values_are_refused_with_the_key_named(change, message):
    with pytest.raises(ConfigError, match=message):
        config_from_mapping({**MINIMAL, **change})


@pytest.mark.parametrize("key", ["skill", "total_steps", "schedule"])
def test_required_keys(key):
    raw = {k: v for k, v in MINIMAL.items() if k != key}
    with pytest.raises(ConfigError, match=f"config key '{key}' is required"):
        config_from_mapping(raw)


def test_not_a_mapping_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="must be a mapping"):
        config_from_mapping([1, 2])
    bad = tmp_path / "bad.yaml"
    bad.write_text("skill: [defend\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_config(bad)
    with pytest.raises(ConfigError, match="cannot read config"):
        load_config(tmp_path / "missing.yaml")


def test_the_learner_interface_episode_end_and_reward_weights_take_their_defaults_and_values():
    config = config_from_mapping(MINIMAL)
    assert (config.action.interface, config.ee_speed_max, config.judge_steps) == ("atacom", None, None)
    assert config.base_weights == {"ee_puck_distance": 1.0, "defend_hit": 1.0, "defend_stop": 1.0,
                                   "defend_conceded": 1.0}
    chosen = config_from_mapping({**MINIMAL, "action": {"interface": "ee_velocity", "speed_max": 2.0},
                                  "episode": {"end_at_hit": True, "judge_steps": 80},
                                  "reward_weights": {"ee_puck_distance": 2, "defend_stop": 1}})
    assert (chosen.ee_speed_max, chosen.judge_steps) == (2.0, 80)
    assert chosen.base_weights == {"ee_puck_distance": 2.0, "defend_stop": 1.0}
    # judge_steps alone does not end episodes at the hit
    assert config_from_mapping({**MINIMAL, "episode": {"judge_steps": 80}}).judge_steps is None


def test_the_posture_interface_takes_its_keys_and_defaults():
    """ee_velocity_posture: the speed as ee_velocity, the posture joints and range given or the defaults; the other
    interfaces have no posture."""
    from control.atacom import DEFAULT_POSTURE_JOINTS, DEFAULT_POSTURE_RANGE, PostureAction

    chosen = config_from_mapping({**MINIMAL, "action": {"interface": "ee_velocity_posture", "speed_max": 2.0,
                                                        "posture_joints": [3, 5], "posture_range": 0.4}})
    assert chosen.action.posture_joints == (3, 5) and chosen.action.posture_range == 0.4
    assert (chosen.ee_speed_max, chosen.ee_posture) == (2.0, PostureAction((3, 5), 0.4))
    default = config_from_mapping({**MINIMAL, "action": {"interface": "ee_velocity_posture"}})
    assert default.ee_speed_max == 1.5
    assert default.ee_posture == PostureAction(DEFAULT_POSTURE_JOINTS, DEFAULT_POSTURE_RANGE)
    assert (DEFAULT_POSTURE_JOINTS, DEFAULT_POSTURE_RANGE) == ((1, 3, 5), 0.6)
    planar = config_from_mapping({**MINIMAL, "robot": "planar3",
                                  "action": {"interface": "ee_velocity_posture", "posture_joints": [0, 2]}})
    assert planar.ee_posture == PostureAction((0, 2), 0.6)
    for interface in ("atacom", "ee_velocity"):
        assert config_from_mapping({**MINIMAL, "action": {"interface": interface}}).ee_posture is None


def test_train_freq_list_becomes_the_tuple_sb3_takes():
    config = config_from_mapping({**MINIMAL, "algorithm_kwargs": {"train_freq": [4, "step"]}})
    assert config.algorithm_kwargs["train_freq"] == (4, "step")


@pytest.mark.parametrize(("name", "skill", "schedule_steps"), [
    ("defend", "defend", 300_000), ("defend_flat", "defend", 300_000), ("counter_attack", "counter_attack", 300_000)])
def test_shipped_configs_load(name, skill, schedule_steps):
    config = load_config(CONFIGS / f"{name}.yaml")
    assert config.name == name and config.skill == skill
    assert config.schedule.total_steps == schedule_steps


def test_the_flat_schedule_switches_reward_stages_where_the_reverse_one_does():
    reverse, flat = load_config(CONFIGS / "defend.yaml"), load_config(CONFIGS / "defend_flat.yaml")
    steps = range(0, 300_000, 1000)
    assert [reverse.schedule.at(s).reward_stage for s in steps] == [flat.schedule.at(s).reward_stage for s in steps]
    assert all(flat.schedule.at(s).ranges == flat.schedule.classes["hard"] for s in steps)


def test_counter_attack_starts_from_a_defend_run():
    config = load_config(CONFIGS / "counter_attack.yaml")
    # resolved: a runs folder that links to a bigger disk resolves there
    assert config.init_from == (ROOT / "runs" / "defend-s0" / "best" / "model.zip").resolve()


HIT_FEATURES = ["ee_progress", "puck_progress", "ee_speed", "goal"]
TEACHER = {"name": "lp_ucb", "features": HIT_FEATURES, "target": {"goal": 1.0}}
HIT_SCHEDULE = {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 100, "reward_stage": 3}]}
HIT_TEACHER = {"skill": "hit", "total_steps": 100, "schedule": HIT_SCHEDULE, "env": {"observe_weights": True},
               "teacher": TEACHER}


def test_a_teacher_section_takes_its_defaults_and_the_evaluation_observes_its_target():
    from curricula.training import observed_coefficients

    config = config_from_mapping(HIT_TEACHER)
    teacher = config.teacher
    assert (teacher.name, teacher.features, teacher.target) == ("lp_ucb", tuple(HIT_FEATURES), {"goal": 1.0})
    assert (teacher.kwargs, teacher.assign, teacher.smoothing) == ({}, "episode", None)
    # the goal alone beside stage 3's constraint weight 1: both 1/sqrt(2)
    # (the hit task's features that are off by default are no teacher features: observed at 0)
    assert observed_coefficients(config) == {"ee_progress": 0.0, "puck_progress": 0.0, "ee_speed": 0.0,
                                             "goal": 1 / 2 ** 0.5, "ee_puck_distance": 0.0,
                                             "strike_point_distance": 0.0, "counter_miss": 0.0,
                                             "shot_aim": 0.0, "counter_hit": 0.0, "constraint": 1 / 2 ** 0.5}
    smooth = config_from_mapping({**HIT_TEACHER, "teacher": {**TEACHER, "smoothing": {"mix": 0.25}}})
    assert smooth.teacher.smoothing.mix == 0.25 and smooth.teacher.smoothing.episodes is None
    both = config_from_mapping({**HIT_TEACHER, "teacher": {**TEACHER, "smoothing": {"mix": 0.5, "episodes": 4}}})
    assert (both.teacher.smoothing.mix, both.teacher.smoothing.episodes) == (0.5, 4)
    assert config_from_mapping(MINIMAL).teacher is None


@pytest.mark.parametrize(("change", "message"), [
    ({"name": "oracle"}, "teacher.name must be one of"),
    ({"nme": "lp_ucb"}, "unknown key teacher.nme"),
    ({"features": HIT_FEATURES[:3]}, "teacher.features must list the hit task's default-weighted features but "
                                    "'constraint'"),
    ({"features": [*HIT_FEATURES, "ee_puck_distance"]}, "teacher.features must list"),
    ({"features": [*HIT_FEATURES, "constraint"]}, "teacher.features must list"),
    ({"target": {"ee_speed": 0.0}}, "teacher.target must give at least one feature a positive weight"),
    ({"target": {"constraint": 1.0}}, "teacher.target names 'constraint', not one of teacher.features"),
    ({"target": {"goal": -1}}, r"teacher.target.goal must be a finite number >= 0"),
    ({"assign": "step"}, "teacher.assign must be one of"),
    ({"kwargs": {"gamma": 0.9}}, "teacher.kwargs: teacher 'lp_ucb' takes no argument"),
    ({"kwargs": {"exploration": -1.0}}, "teacher.kwargs: "),
    ({"smoothing": {"episodes": 0}}, "teacher.smoothing: episodes must be"),
    ({"smoothing": {"mix": 1.0}}, r"teacher.smoothing: mix must lie in \[0, 1\)"),
    ({"smoothing": {"steps": 3}}, "teacher.smoothing must be null or a mapping of episodes"),
    ({"smoothing": {}}, "teacher.smoothing must be null or a mapping of episodes"),
])
def test_bad_teacher_sections_are_refused_with_the_key_named(change, message):
    with pytest.raises(ConfigError, match=message):
        config_from_mapping({**HIT_TEACHER, "teacher": {**TEACHER, **change}})


@pytest.mark.parametrize("key", ["name", "features", "target"])
def test_a_teacher_needs_its_name_features_and_target(key):
    with pytest.raises(ConfigError, match=f"teacher.{key} is required"):
        config_from_mapping({**HIT_TEACHER, "teacher": {k: v for k, v in TEACHER.items() if k != key}})


def test_a_teacher_refuses_configs_where_its_weights_would_be_ambiguous():
    with pytest.raises(ConfigError, match="teacher needs env.observe_weights true"):
        config_from_mapping({**HIT_TEACHER, "env": {}})
    stage_2 = {"classes": {"hard": {}}, "phases": [{"hold": "hard", "steps": 100, "reward_stage": 2}]}
    with pytest.raises(ConfigError, match="teacher with schedule reward_stage 2"):
        config_from_mapping({**HIT_TEACHER, "schedule": stage_2})
    with pytest.raises(ConfigError, match="teacher with warm_start"):
        config_from_mapping({**HIT_TEACHER, "warm_start": {"episodes": 2}})


def test_the_shipped_teacher_config_and_experiment_load():
    from curricula.experiment import load_experiment

    config = load_config(CONFIGS / "hit_teacher.yaml")
    assert config.skill == "hit" and config.env["observe_weights"] is True and config.teacher.name == "lp_ucb"
    # SAC's sizes are the defend config's
    assert config.algorithm_kwargs == load_config(CONFIGS / "defend.yaml").algorithm_kwargs
    experiment = load_experiment(ROOT / "curricula" / "experiments" / "hit-teachers.yaml")
    assert [t.label for t in experiment.teachers] == ["none", "random", "reward_ucb", "lp_ucb", "alp_gmm",
                                                      "discounted_ucb", "lp_ucb_smooth"]
    assert experiment.seeds == (0, 1, 2) and experiment.steps == config.total_steps
    assert experiment.out == (ROOT / "runs" / "hit-teachers").resolve()


RESIDUAL = {**MINIMAL, "skill": "hit", "machine_state": "hit", "residual": {}}


def test_a_residual_section_takes_its_defaults_and_the_shipped_residual_configs_load():
    from policies.learned import DEFAULT_RESIDUAL_SCALE

    residual = config_from_mapping(RESIDUAL).residual
    assert (residual.agent, residual.scale, residual.initial_std) == ("baseline", DEFAULT_RESIDUAL_SCALE, 1.0)
    assert config_from_mapping({**RESIDUAL, "residual": {"scale": 2}}).residual.scale == 2.0
    assert config_from_mapping(MINIMAL).residual is None
    # 0 steps: the zero start alone, the script played through the residual's path
    assert config_from_mapping({**RESIDUAL, "total_steps": 0}).total_steps == 0
    # defend.yaml's sizes; a slower, delayed and anchored actor at a fixed entropy; residuals at most 0.2 wide
    residual_sac = {**load_config(CONFIGS / "defend.yaml").algorithm_kwargs, "learning_rate": 0.0001,
                    "ent_coef": 0.001, "actor_delay": 5000, "anchor_weight": 0.05}
    for name, skill in (("hit_residual", "hit"), ("defend_residual", "defend"), ("prepare_residual", "prepare")):
        config = load_config(CONFIGS / f"{name}.yaml")
        assert (config.skill, config.machine_state, config.residual.agent) == (skill, skill, "baseline")
        assert (config.algorithm, config.residual.scale, config.residual.initial_std) == ("AnchoredSAC", 0.2, 1.0)
        assert config.algorithm_kwargs == residual_sac and config.observe_command is True
        assert (config.total_steps, config.evaluation.episodes, config.evaluation.every_steps) == (100_000, 200, 10_000)
        assert config.schedule.at(0).reward_stage == 3 and config.atacom_overrides == dict(ATACOM_OVERRIDES)


def test_the_strike_residual_trains_on_the_striker_under_its_controller_for_speed_aim_and_goal():
    config = load_config(CONFIGS / "hit_strike_residual.yaml")
    assert (config.skill, config.machine_state, config.residual.agent, config.residual.scale) == (
        "hit", "hit", "striker", 0.2)
    assert config.base_weights == {"goal": 1.0, "counter_hit": 1.0, "shot_aim": 2.0}
    assert config.judge_steps is not None and config.schedule.at(0).reward_stage == 3
    striker = resolve_participant("striker").params["atacom_config"]
    assert config.atacom == load_atacom_config(None, **{**ATACOM_OVERRIDES, **striker})
    assert config.atacom.posture_scaling is True and config.atacom.height_mode == "equality"


@pytest.mark.parametrize(("change", "message"), [
    ({"residual": {"scale": 0}}, r"residual\.scale must be a number > 0, got 0"),
    ({"residual": {"scale": 2.5}}, r"residual\.scale must be a number in \(0, 2\.0\], got 2\.5"),
    ({"residual": {"scale": "big"}}, r"residual\.scale must be a number > 0, got 'big'"),
    ({"residual": {"scael": 1.0}}, r"unknown key residual\.scael; valid: agent, initial_std, scale"),
    ({"residual": {"initial_std": 1.5}}, r"residual\.initial_std must be a number in \(0, 1\], got 1\.5"),
    ({"residual": "baseline"}, "residual must be a mapping, got 'baseline'"),
    ({"residual": {"agent": "nobody"}}, r"residual\.agent: unknown agent version 'nobody'"),
    ({"residual": {"agent": "guard"}}, r"residual\.agent 'guard' is built by agent\.simple:build_goal_guard; a "
                                       r"residual corrects a state of a machine"),
    ({"machine_state": None}, "residual needs machine_state"),
    ({"warm_start": {"episodes": 2}}, "residual with warm_start: .* drop one of them"),
    ({"algorithm_kwargs": {"use_sde": True}}, r"residual with algorithm_kwargs\.use_sde"),
])
def test_bad_residual_sections_are_refused_with_the_key_named(change, message):
    with pytest.raises(ConfigError, match=message):
        config_from_mapping({**RESIDUAL, **change})


def test_a_residual_with_a_teacher_is_refused():
    with pytest.raises(ConfigError, match="residual with teacher: the shadow machine plays with the schedule's "
                                          "weights"):
        config_from_mapping({**HIT_TEACHER, "machine_state": "hit", "residual": {}})


#: the run folders a from-scratch config may start from (init_from), each with the config that trains it from
#: nothing and its learner (an SBX learner loads only an SBX run's weights): as the seed started its counter-attack
#: from its defend policy, a counter-attack starts from a from-scratch defend or hit run (issue 30)
FROM_SCRATCH_STARTS = {
    "defend-s0": ("scratch/defend.yaml", "SAC"),
    "hit-s0": ("scratch/hit.yaml", "SAC"),
    "HQ-s0": ("levers/hit-sbx_utd1-aim-posture.yaml", "SBX_SAC"),
}


@pytest.mark.parametrize("path", sorted((CONFIGS / "scratch").rglob("*.yaml")), ids=lambda p: p.stem)
def test_the_from_scratch_configs_load_and_start_from_nothing(path):
    """Every config of curricula/configs/scratch trains from scratch: no warm start, residual or teacher, and no
    init_from but one that starts from a run of another from-scratch config of the same learner (FROM_SCRATCH_STARTS:
    a counter-attack from the defend or the hit, the fast strike's levers from the hit), whose command its comment
    gives. A lever of an SBX learner loads where the optional jax extra is installed."""
    import yaml

    from curricula.config import JAX_ALGORITHMS

    raw = yaml.safe_load(path.read_text())
    jax_learner = raw.get("algorithm") in JAX_ALGORITHMS
    if jax_learner:
        pytest.importorskip("sbx")
    config = load_config(path)
    assert (config.warm_start, config.residual, config.teacher) == (None, None, None)
    # init_from is checked as written: resolving it follows a runs/ folder that links outside the work tree
    if raw.get("init_from") is not None:
        run = raw["init_from"].removesuffix("/best/model.zip").rpartition("/runs/scratch/")[2]
        assert run in FROM_SCRATCH_STARTS, raw["init_from"]
        start_config, start_algorithm = FROM_SCRATCH_STARTS[run]
        assert raw["algorithm"] == start_algorithm
        assert config.init_from == (path.parent / raw["init_from"]).resolve()
        assert start_config in path.read_text()  # the comment gives the start run's command
    else:
        assert config.init_from is None
    # the fast strike's levers raise the EE speed ceiling (issue 31); every other recipe keeps 1.5 m/s
    assert config.ee_speed_max == (2.5 if "fast_strike" in path.stem else 1.5)


def test_train_without_a_config_reads_the_from_scratch_recipe_where_a_skill_has_one():
    from curricula.cli import default_config

    for skill in ("defend", "hit", "prepare", "counter_attack"):
        assert default_config(skill) == CONFIGS / "scratch" / f"{skill}.yaml"
        assert load_config(default_config(skill)).ee_speed_max == 1.5
