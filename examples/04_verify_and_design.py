"""Prove the composite controller right on the default scenario, then find fewer sensors."""

import sensynth as ss
from sensynth.gridworld import Scenario

game, sol = Scenario.default().solve()
v = ss.verify(game, sol, mode="paper")
print(
    f"{v.configurations:,} configurations, dead-end free: {v.dead_end_free}, "
    f"almost sure: {v.almost_sure}"
)
assert v.dead_end_free and v.almost_sure
design = ss.design_sensors(game, sol)
print(f"{len(design.sensors)} of {design.candidates} sensors suffice: {design.sensors}")
smaller = game.with_sensors(design.sensors)
assert ss.verify(smaller, sol).almost_sure
