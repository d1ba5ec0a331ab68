"""The disc blade, shared by both models."""

from __future__ import annotations

from pydantic import model_validator

from discforce.config.schema import Angle, Length, Model


class Disc(Model):
    """A flat circular blade with a bevelled rim.

    Defaults: the paper's blade (Khosravani et al. 2023, section 2.1): 460 mm diameter, 6 mm thick,
    16 deg edge wedge angle. The wide-blade model uses the radius only.
    """

    diameter: Length(0.0, 5.0) = 0.46
    thickness: Length(0.0, 0.1) = 0.006
    bevel: Angle(0.0, 90.0, lo_open=True, hi_open=True) = 16.0

    @model_validator(mode="after")
    def _thin(self):
        if self.thickness >= 0.5 * self.diameter:
            raise ValueError(f"thickness {self.thickness:g} m must be below half the diameter")
        return self

    @property
    def radius(self) -> float:
        """r (m)."""
        return 0.5 * self.diameter
