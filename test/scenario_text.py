"""Test helper: the head of a small paper-scene scenario file, as YAML text; a test adds its cases."""

#: start, goal, two of the paper's obstacles and the zone, ending at ``cases:``
PAPER_SCENE_HEAD = """start_q: [0.0, 0.0, 1.5707963267948966, 0.0, 0.0, 0.0, 0.5, 0.3]
goal: [3.5, 2.0, 1.0]
obstacles:
  - {type: cylinder, center: [0.7, 0.4, 0.1], radius: 0.25, height: 0.2}
  - {type: sphere,   center: [0.5, 1.3, 0.7], radius: 0.25}
safety_zone: 0.5
cases:
"""
