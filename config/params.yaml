# Parameters of the mobmanip_planner nodes, for `--ros-args --params-file config/params.yaml`
# (installed to share/mobmanip_planner/config/). Every value here is the node's default; edit a
# copy. Ranges are checked at start-up (msg_docs/nodes.md); a bad value stops the node (exit 2).
# Keys match the default node names in any namespace (/**/name), so the file serves -r __ns:=/robot1 too.
/**/mobmanip_planner:
  ros__parameters:
    scenario: ""                   # empty: config/paper_scenario.yaml
    case: sim2
    robot: ""                      # empty: the scenario's robot (paper, tiago or a robot file)
    control_rate_hz: 100.0
    world_frame: world
    state_timeout_s: 0.25          # stale after this long without a measurement (at least 5 stream periods)
    resume_after_s: 0.3            # good measurements needed after an implausible one
    status_rate_hz: 10.0
    markers_rate_hz: 10.0
    use_scenario_obstacles: true
    base_from_odom: false          # true: base pose and twist from nav_msgs/Odometry on odom
    limit_margin: 0.1              # m or rad beyond a joint limit: implausible
    max_speed: 200.0               # m/s or rad/s: implausible above
    obstacle_range_m: 6.0
    obstacle_max_z_m: 3.0
    max_obstacles: 256             # nearest kept; a new set is swapped in within a control period
    realtime_priority: 20          # SCHED_FIFO of the control thread where permitted; 0: ordinary

/**/mobmanip_plant:
  ros__parameters:
    scenario: ""
    case: sim2
    robot: ""                      # empty: the scenario's robot (paper, tiago or a robot file)
    rate_hz: 100.0
    plant_step_s: 0.0              # 0: the case's plant_step_s
    command_timeout_s: 0.5
    on_command_timeout: brake      # brake | zero
    max_step_s: 0.02               # a command is held for at most this much simulated time (stalls pause)
    world_frame: world
    base_frame: ""                 # empty: the URDF's root link (base_link for the paper robot)
    publish_tf: true               # where tf2_msgs is installed

/**/mobmanip_scenario:
  ros__parameters:
    scenario: ""
    publish_goal: false
    world_frame: ""
