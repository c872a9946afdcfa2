"""Pure numpy mathematics of the paper: no rclpy import anywhere below this package."""
