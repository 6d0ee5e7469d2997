"""The 3-D view: one self-contained HTML file (three.js inlined) of a compiled vehicle.

``design_view`` shows the vehicle with its centres of gravity and buoyancy and its thruster
axes; ``playback_view`` flies it through a trajectory (a ``urblc run`` CSV). See docs/view.md.
"""

from urblc.view.html import design_view, playback_view, write_html

__all__ = ["design_view", "playback_view", "write_html"]
