"""The skills floor: the base skills the strategy switches between, each in its own module.

- :mod:`policies.skill`: the interface (``SkillContext``, ``Skill``).
- :mod:`policies.learned`: weights-only skill checkpoints (manifest + safetensors actor), ``LearnedSkill`` that
  plays one and ``LearningObserver`` that builds the task envs' learning observation from what the agent sees.
- :mod:`policies.home`, :mod:`policies.defend`, :mod:`policies.counter_attack`, :mod:`policies.hit`,
  :mod:`policies.prepare`: the scripted skills, each with its parameter dataclass (``HomeParams``, ...; the
  defaults are the shipped baseline's values).
- :mod:`policies.geometry`: the planning box, the contact distance, the goal and ``move`` (the saturated P law
  through the shared ATACOM controller's projection) that every scripted skill drives with.
- :mod:`policies.shots`: shot planning (direct or bank) and the clearance of a shot past the opponent's mallet.
- :mod:`policies.opponent`: the opponent tracker (periodic fit of the opponent mallet's motion).
"""
