"""Mode shapes, static deflections and motions of an elastic model in a meshcat viewer.

:class:`Viewer` is the entry point; the scene is built by :mod:`~pkm_pin.viewer.scene` from
the parts of :mod:`~pkm_pin.viewer.skeleton` (beams, nodes; markers sized by
:mod:`~pkm_pin.viewer.markers`) and :mod:`~pkm_pin.viewer.meshes`
(the robot's visual meshes cut per node), moved as :mod:`~pkm_pin.viewer.motion` says and
keyframed by :mod:`~pkm_pin.viewer.animation` (a motion of the robot by
:mod:`~pkm_pin.viewer.motion_view`); :mod:`~pkm_pin.viewer.server` runs meshcat on 127.0.0.1
only. meshcat is imported when a viewer starts.
"""

from pkm_pin.errors import ViewerError
from pkm_pin.viewer.animation import mode_folder
from pkm_pin.viewer.meshcat_viewer import Viewer
from pkm_pin.viewer.motion_view import motion_folder

__all__ = ["Viewer", "ViewerError", "mode_folder", "motion_folder"]
