"""The towing vehicles, each with a hitch behind its rear axle: the linear single-track car
(``bicycle``: TowingCar.fmu) and the nonlinear planar single-track vehicle with drive,
brake and standstill (``planar``: TowingVehicle.fmu, TowingVehicleNative.fmu); their
parameters in ``params``."""

from .bicycle import BicycleCar, lane_path

__all__ = ["BicycleCar", "lane_path"]
