"""ROS 2 (Jazzy, rclpy) layer of mobmanip_planner: the nodes and their message conversions.

Nodes (one class per module, each with ``main()``; console scripts in ``setup.py``):

* :mod:`.planner_node` (``mobmanip-planner``): the planner of ``core/planning/planner.py`` at the control rate.
* :mod:`.plant_node` (``mobmanip-plant``): the simulated robot of ``core/sim/plant.py`` in wall time.
* :mod:`.scenario_node` (``mobmanip-scenario``): a scenario's obstacles (transient-local) and goal.
* :mod:`.record_node` (``mobmanip-record``): serialized messages of the contract topics to MCAP.
* :mod:`.replay_node` (``mobmanip-replay``): an MCAP file back onto its topics at recorded timing.

:mod:`.conversions` turns plain values into messages and checks incoming ones; :mod:`.qos`
holds the QoS profiles and the subscription that matches any publisher; :mod:`.params` declares
parameters with descriptors. Topics, QoS and behaviour on bad input: ``msg_docs/nodes.md``.
Only these modules import rclpy; ``core/``, ``recording/`` and ``visual/`` stay ROS-free.
"""
