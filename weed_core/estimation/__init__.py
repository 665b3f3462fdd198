"""Pose estimation: a Kalman filter fusing odometry and gyro with GPS and compass."""

from weed_core.estimation.ekf import PoseEstimator, PoseFilter, TruthEstimator

__all__ = ["PoseEstimator", "PoseFilter", "TruthEstimator"]
