//! The teleop controller supervisor: its actions, the control loop glue, and the simulated teleoperation experiments (tapping, impact, MEC). (Being built.)
