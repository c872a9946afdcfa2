"""At most half a turn to go (beyond the paper): e_a kept within pi plus a band.

theta_a (eq. 11) is kept continuous by Atan2c, so when the direction of h* wanders round
the circle (h* small against pose noise: at a saddle, near a held reference) theta_a
winds up, e_a = theta_a - theta reaches many turns, and u1 = k1 e_a + d(theta_a)/dt makes
the robot unwind them on the spot although one turn means the same direction as none.
``HeadingBound`` takes 2 pi off theta_a (and so off e_a) whenever |e_a| exceeds
pi + ``band``: the robot never has more than half a turn plus the band to go, and the band
keeps the choice of side from flipping while |e_a| is near pi. d(theta_a)/dt is
unchanged, and theta_a stays continuous from then on (the next Atan2c continues from the
shifted value). Off, and while |e_a| <= pi + band, the law's output is returned unchanged.
"""

from __future__ import annotations

import math

from vfo_avoid_ros.control.vfo import VfoOutput

TWO_PI = 2.0 * math.pi


class HeadingBound:
    """Keeps |e_a| <= pi + band by whole turns of theta_a."""

    def __init__(self, enabled: bool = False, band: float = 0.5) -> None:
        self.enabled = enabled
        self.band = band

    def bound(self, law: VfoOutput, k1: float) -> VfoOutput:
        """Return ``law`` with theta_a, e_a and u1 shifted by whole turns, or unchanged."""
        if not self.enabled or abs(law.e_a) <= math.pi + self.band:
            return law
        turns = math.floor((law.e_a + math.pi) / TWO_PI)
        shift = TWO_PI * turns
        e_a = law.e_a - shift
        return law._replace(theta_a=law.theta_a - shift, e_a=e_a, u1=k1 * e_a + law.dtheta_a)
