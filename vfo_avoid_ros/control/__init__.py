"""The control law: what runs on the robot (paper Sec. 3-5), plain numpy, no rclpy.

The APF (eq. 2-5, 10), the VFO law with an exact d(theta_a)/dt (eq. 8-12), the wheel map
and the curvature-preserving scaling (eq. 37-39), reference freezing (A2), the saddle-point
escape (Remark 4.1), the zone tests (Delta, Gamma, D), the scene checks (A1, A3, R - r),
the references the law tracks and ``controller.VfoController``, which composes them into
one control step. The options beyond the paper (delay compensation, the sampled-data
pieces, deadlock-free freezing) are small modules the controller calls through named hooks.
The persistent-excitation scan is ``excitation``; ``controller_types.Controller`` is the
protocol the law and the baselines share. Its parameters are declared in ``config`` (the
one room below this one); nothing here imports from the other rooms of the package.
"""
