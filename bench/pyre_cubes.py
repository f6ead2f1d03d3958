"""The weather and fuel inputs that both pyretechnics scripts give its level-set solver: one
value per input over the whole space-time cube unless an array is given (fuel model, slope and
aspect rasters). Dry short-grass moistures and a 20 km/h 10 m wind throughout."""
import numpy as np
from pyretechnics.space_time_cube import SpaceTimeCube


def cubes(shape, adjust, fuel=1, upwind=225.0, slope=0.0, aspect=0.0):
    """`upwind` is where the wind blows from (degrees clockwise from north); `adjust` scales
    every spread rate (`weather_spread_adjustment`)."""
    const = lambda v: SpaceTimeCube(shape, v if isinstance(v, np.ndarray) else np.float32(v))
    return {
        "slope": const(slope),
        "aspect": const(aspect),
        "fuel_model": const(fuel),
        "canopy_cover": const(0.0),
        "canopy_height": const(0.0),
        "canopy_base_height": const(0.0),
        "canopy_bulk_density": const(0.0),
        "wind_speed_10m": const(20.0),  # km/h
        "upwind_direction": const(upwind),
        "fuel_moisture_dead_1hr": const(0.05),
        "fuel_moisture_dead_10hr": const(0.07),
        "fuel_moisture_dead_100hr": const(0.09),
        "fuel_moisture_live_herbaceous": const(0.6),
        "fuel_moisture_live_woody": const(0.9),
        "foliar_moisture": const(0.9),
        "weather_spread_adjustment": const(adjust),
    }
