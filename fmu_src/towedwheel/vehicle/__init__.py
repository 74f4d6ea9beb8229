"""The towing vehicle: a linear single-track car with a hitch behind its rear axle."""

from .bicycle import BicycleCar, lane_path

__all__ = ["BicycleCar", "lane_path"]
