"""The paper's robot side (section V): the observer of x, x-dot, w and p from what the robot senses (`observe`),
the steady-state Kalman estimator (`estimator`), the walk generator (`gait`, its compiled tick `gait_kernel`, the
state vector's `slots`), the policy lookup and section V-B ankle table in the control loop (`controller`), and the
RoboCup baselines beside the learned tables (`baselines`)."""
