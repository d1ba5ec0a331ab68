"""Semi-analytical disc model: wide-blade passive failure applied element by element to the active
part of the disc's chord (Khosravani et al. 2023, section 2.2; spec ``analytical-model.md``).

>>> from discforce.analytical import predict, Operation
>>> p = predict(Operation(sweep="45 deg", tilt=0, depth="67 mm", speed="2 km/h"))
"""

from discforce.analytical.inputs import Operation, Options, Soil
from discforce.analytical.model import Prediction, predict
from discforce.analytical.presets import soil_preset
from discforce.analytical.vectorised import Predictions, predict_many

__all__ = ["Operation", "Options", "Prediction", "Predictions", "Soil", "predict", "predict_many", "soil_preset"]
