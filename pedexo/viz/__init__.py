"""Stage 5, viz: browser playback with meshcat (live on 127.0.0.1, or a self-contained HTML
page) and the figures (matplotlib, PNG).

Input: a :class:`~pedexo.Gait` or a :class:`~pedexo.Simulation`. ``import pedexo`` does not load
this stage (meshcat and matplotlib are heavy); ``pedexo.play``, ``pedexo.export_html`` and
``pedexo.viz`` load it on first use.
"""

from __future__ import annotations

from .playback import (
    animate,
    export_html,
    export_html_trajectory,
    html_page,
    notebook_html,
    play,
    play_trajectory,
)
from .plots import (
    plot_cycle_comparison,
    plot_joint_angles,
    plot_normative,
    plot_phase_portraits,
    plot_reference_gait,
    plot_torques,
    save_all_plots,
)

__all__ = [
    "animate",
    "export_html",
    "export_html_trajectory",
    "html_page",
    "notebook_html",
    "play",
    "play_trajectory",
    "plot_cycle_comparison",
    "plot_joint_angles",
    "plot_normative",
    "plot_phase_portraits",
    "plot_reference_gait",
    "plot_torques",
    "save_all_plots",
]
