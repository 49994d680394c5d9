"""The paper's Wumpus experiment from Python: scenario, product, solution, simulation."""

from sensynth.gridworld import Scenario, experiment

scenario = Scenario.default().with_options(steps=500, seed=1)
result = experiment.run(scenario)
fig = result.figures()
for key in (
    "states",
    "edges",
    "build_s",
    "solve_s",
    "f_visits",
    "sensing_actions",
    "max_belief",
    "mean_decision_us",
    "dead_ends",
    "crashes",
):
    print(f"{key:18s} {fig[key]}")
assert fig["crashes"] == 0 and fig["dead_ends"] == 0
