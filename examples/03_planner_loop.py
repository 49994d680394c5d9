"""Driving the planner from your own loop (an outside simulator or a real robot).

The planner only sees observations; this script plays the world itself and reports them.
"""

import numpy as np

import sensynth as ss
from sensynth.gridworld import Scenario

game, sol = Scenario.default().solve()
planner = ss.Planner(game, sol, mode="paper", seed=7)
rng = np.random.default_rng(7)
q = int(game.initial[rng.integers(len(game.initial))])  # the true state, hidden from the planner
planner.reset(state=q)
sensed = moved = 0
for _ in range(300):
    if game.owner[q] == ss.Player.SYSTEM:
        d = planner.decide()
        if isinstance(d, ss.Sense):
            planner.sensed(d.sensor, bool(game.sensor_truth(d.sensor)[q]))  # the sensor's answer
            sensed += 1
            continue
        q = game.successor(q, d.action)
        planner.acted(d.action, int(game.obs[q]))
        moved += 1
    else:
        acts = game.action_names(q)
        q = game.successor(q, acts[rng.integers(len(acts))])
        planner.env_moved(int(game.obs[q]))
    assert q in planner.belief  # the belief always holds the true state
print(f"{moved} moves, {sensed} sensing actions, belief now {len(planner.belief)} states")
