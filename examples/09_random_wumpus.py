"""A random Wumpus: a world lost against an adversary, won almost surely against chance.

`data/random_wumpus.toml` is the paper's 7x7 world with the Wumpus roaming the whole 5x5
square around the centre room r2, r2 included. An adversarial Wumpus shuttles between the two
cells of r2 and wins; a random one (`moves = "random"`) leaves r2 with probability 1, so the
task holds almost surely: `ss.solve` then computes the almost-sure winning region, and the
composite controller, the simulator, the verifier and the exported controller work on it.
"""

from pathlib import Path

import sensynth as ss
from sensynth.gridworld import Scenario, experiment

HERE = Path(__file__).parent / "data"

scenario = Scenario.load(HERE / "random_wumpus.toml")

# The same world against an adversarial Wumpus: not winnable even with complete information.
adversarial = scenario.with_wumpus_moves("adversarial")
_, sol_a = adversarial.solve()
print(
    f"adversarial Wumpus: {sol_a.semantics} winning, initial belief winning: "
    f"{sol_a.initial_winning} ({len(sol_a.losing_initial)} losing initial states)"
)
assert not sol_a.initial_winning

# The random Wumpus: Win1 is the almost-sure region, and the initial belief is in it.
result = experiment.run(scenario.with_options(steps=1000, seed=0))
fig = result.figures()
print(
    f"random Wumpus: {fig['semantics']} winning, initial belief winning: {fig['initial_winning']}"
)
print(
    f"  1000 steps: {fig['f_visits']} visits to F, {fig['sensing_actions']} sensing actions, "
    f"{fig['crashes']} crashes, {fig['dead_ends']} dead ends"
)
assert fig["semantics"] == "almost-sure" and fig["f_visits"] > 0 and fig["crashes"] == 0

# The closed loop, verified exactly: dead-end free and almost-sure winning.
v = ss.verify(result.game, result.solution, mode="paper")
print(
    f"  verified (mode paper): {v.beliefs:,} beliefs, dead-end free: {v.dead_end_free}, "
    f"almost sure: {v.almost_sure}"
)
assert v.complete and v.dead_end_free and v.almost_sure

# The exported controller says which question it answers.
machine = ss.export_controller(result.game, result.solution)
print(
    f"  exported controller: {machine.num_nodes:,} nodes, semantics "
    f"{machine.document()['semantics']!r}"
)
