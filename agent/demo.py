"""A short demo rollout: a served puck, the goal guard against the statue for ten seconds, printed as it happens.

``python -m agent.demo [--video out.mp4]``; the README's main job is the quick tournament, this is the smallest
end-to-end check of the world.
"""

from __future__ import annotations

import argparse

from agent.simple import GoalGuardAgent
from arena.agents import HoldAgent
from arena.match import LocalPlayer, play_match
from arena.world import AirHockeyWorld


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--video", default=None)
    args = parser.parse_args()
    world = AirHockeyWorld("iiwa14", 2)
    players = (LocalPlayer(GoalGuardAgent(world.env_info(1))), LocalPlayer(HoldAgent(world.env_info(2))))
    result = play_match(players, steps=args.steps, seed=0, record=args.video is not None)
    for event in result.events:
        print(event)
    print(f"score {result.score}, penalties {result.penalty_points}, {result.steps} steps in {result.wall_s:.2f} s")
    if args.video:
        from arena.render import write_video

        print("wrote", write_video(world.model, result.recording, args.video, every=2))


if __name__ == "__main__":
    main()
