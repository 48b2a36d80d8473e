# The built-in "pillars" scenario as YAML (needs pyyaml), with a rolling boulder
# that moves diagonally and a smaller group: 8 agents in a diamond.
#
#   gridform simulate examples/pillars_yaml.yaml --out out/pillars_yaml
name: pillars_yaml
description: Eight agents in a diamond cross random-32-32-10 with a rolling boulder
agents: 8
start: [28, 5]
goal: [3, 27]
policy: safe
world:
  map: random-32-32-10.map   # a map bundled with gridform (found wherever it is installed)
formation:
  name: diamond
moving_obstacles:
  - name: boulder
    start: [2, 2]
    velocity: [1, 1]
    steps: 25
    footprint: [[0, 0], [0, 1], [1, 0], [1, 1]]
