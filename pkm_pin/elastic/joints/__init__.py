"""What the elastic layer knows of a robot's joints besides their connections
(:mod:`pkm_pin.elastic.connections`):

* :mod:`~pkm_pin.elastic.joints.rules`: the one JointSpec rule with the robot's context
  (``resolved_joint_spec``, ``joint_state``);
* :mod:`~pkm_pin.elastic.joints.masses`: a joint's own mass and inertia, as point masses on its
  two nodes;
* :mod:`~pkm_pin.elastic.joints.twists`: every connection's joint matrix ``H`` in one batch.
"""
