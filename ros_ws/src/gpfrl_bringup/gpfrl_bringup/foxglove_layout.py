"""The Foxglove layout of the Khepera graph, built with the SDK's layout classes.

    python -m gpfrl_bringup.foxglove_layout [docs/foxglove/gpfrl_khepera.json]

writes the layout the repository ships (``tests/test_foxglove_live.py`` checks that the file is
what this module builds). In Foxglove: *Layouts* > *Import from file*; it works the same with a
recording (``runs/khepera-<time>/recording/*.mcap``) and with the live view
(``ws://localhost:8765``), since both carry the same topics.

The 3D view (left) shows the world (``/sim/scene``), the robot's body and IR rays
(``/robot/markers``), the frames of ``/tf`` and ``/tf_static`` and the odometry (``/odom``)
from above, in the ``map`` frame, following ``base_link``. On the right, as plots over time:
the 9 ring IR readings (``/ir/proximity``), the wheel commands and speeds (``/wheel_cmd``,
``/joint_states``), the learning signals (``/gpfrl/reward``, ``/gpfrl/internal_reinforcement``,
the actors' probabilities ``/gpfrl/probabilities``) and the collisions (``/sim/collisions``);
a teleop pad publishing ``geometry_msgs/msg/Twist`` on ``/cmd_vel`` (live only).
"""

from __future__ import annotations

import sys
from pathlib import Path

import foxglove.layouts as fl

from khepera3 import robot

#: Where the repository keeps the layout (relative to its root).
LAYOUT_FILE = Path("docs/foxglove/gpfrl_khepera.json")
RING_COLOURS = ("#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1",
                "#ff9da7", "#9c755f")  # fmt: skip


def _plot(title: str, series: list[tuple[str, str]], y_min: float | None = None,
          y_max: float | None = None) -> fl.PlotPanel:  # fmt: skip
    return fl.PlotPanel(
        title=title,
        config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=path, label=label) for path, label in series],
            min_y_value=y_min, max_y_value=y_max, show_legend=True, legend_display="top",
            time_range="all",
        ),
    )  # fmt: skip


def _three_dee() -> fl.ThreeDeePanel:
    topics = {
        "/sim/scene": fl.BaseRendererRosMarkerTopicSettings(visible=True),
        "/robot/markers": fl.BaseRendererRosMarkerTopicSettings(visible=True),
        "/odom": fl.BaseRendererPoseTopicSettings(visible=True, type="arrow",
                                                  show_covariance=True),
        "/sim/pose": fl.BaseRendererPoseTopicSettings(visible=False, type="axis"),
    }
    return fl.ThreeDeePanel(
        title="the robot in its world",
        config=fl.ThreeDeeConfig(
            fixed_frame="map", follow_tf="base_link", follow_mode="follow-position",
            camera_state=fl.ThreeDeeCameraState(distance=1.6, perspective=False, phi=0.0,
                                                target_offset=(0.0, 0.0, 0.0)),
            topics=topics,
            layers={"grid": fl.BaseRendererGridLayerSettings(frame_id="map", size=2.0,
                                                            divisions=20)},
        ),
    )


def layout() -> fl.Layout:
    """The layout: the 3D view beside the plots and the teleop pad."""
    ring = [(f"/ir/proximity.proximity[{i}]", robot.IR_NAMES[i]) for i in robot.RING]
    wheels = [("/wheel_cmd.left", "command left (m/s)"), ("/wheel_cmd.right", "command right"),
              ("/joint_states.velocity[0]", "left wheel (rad/s)"),
              ("/joint_states.velocity[1]", "right wheel (rad/s)")]  # fmt: skip
    learning = [("/gpfrl/reward.data[0]", "reward (front agent)"),
                ("/gpfrl/internal_reinforcement.data[0]", "internal reinforcement"),
                ("/sim/collisions.data", "collisions (count)")]  # fmt: skip
    probabilities = [(f"/gpfrl/probabilities.data[{i}]", f"agent {i}") for i in range(4)]
    plots = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=1, content=_plot("IR proximity (0-1)", ring, 0.0, 1.0)),
        fl.SplitItem(proportion=1, content=_plot("wheels", wheels)),
        fl.SplitItem(proportion=1, content=_plot("learning", learning)),
        fl.SplitItem(proportion=1, content=_plot("actors' probabilities", probabilities,
                                                 0.0, 1.0)),
    ])
    teleop = fl.TeleopPanel(title="teleop (live view only)",
                            config=fl.TeleopConfig(topic="/cmd_vel", publish_rate=10.0))
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=4, content=plots),
        fl.SplitItem(proportion=1, content=teleop),
    ])  # fmt: skip
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=_three_dee()),
        fl.SplitItem(proportion=2, content=right),
    ]))  # fmt: skip


def layout_json() -> str:
    """The layout file's text (JSON, one trailing newline)."""
    return layout().to_json() + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 1:
        print("usage: python -m gpfrl_bringup.foxglove_layout [FILE]", file=sys.stderr)
        return 2
    path = Path(args[0]) if args else LAYOUT_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(layout_json())
    print(f"foxglove_layout: wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
