"""The mission simulator: closed loop of robot, sensors, estimator and executive."""
