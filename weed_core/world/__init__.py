"""World geometry in the local frame: obstacles, hazards, targets, geofence, ray casting."""

from weed_core.world.geoapprox import GeoApprox
from weed_core.world.model import GeofenceWatch, WorldModel, build_world
from weed_core.world.raycast import EdgeCache, cast_rays

__all__ = ["EdgeCache", "GeoApprox", "GeofenceWatch", "WorldModel", "build_world", "cast_rays"]
