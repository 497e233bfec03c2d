"""Queries on pinocchio's frame tree: links, their joints, parents, children and frames.

Pinocchio's URDF parser turns every URDF link into a ``BODY`` frame, every movable URDF joint
into a joint plus a ``JOINT`` frame, and every fixed URDF joint into a ``FIXED_JOINT`` frame.
A ``BODY`` frame's ``parentFrame`` is the (FIXED_)JOINT frame it hangs from, whose
``parentFrame`` is the parent link's ``BODY`` frame. All placements here are expressed in the
frame of the pinocchio joint that carries the link (``Frame.parentJoint``), which is constant.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pkm_pin.errors import UnknownNameError
from pkm_pin.geometry import frame_indices

_BODY, _JOINT, _FIXED = pin.FrameType.BODY, pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT


class LinkTree:
    """Read-only view of the link/joint tree of a pinocchio model.

    Args:
        model: the pinocchio model (never modified).
    """

    def __init__(self, model: pin.Model):
        self.model = model
        fr = model.frames
        self._fid = frame_indices(model)
        self.links = [f.name for f in fr if f.type == _BODY]
        self._link_fid = {f.name: i for i, f in enumerate(fr) if f.type == _BODY}
        self._children = {l: [] for l in self.links}
        self._parent = {}
        for l in self._link_fid:
            p = self.parent_link(l)
            self._parent[l] = p
            if p is not None:
                self._children[p].append(l)
        fixed = [f.name for i, f in enumerate(fr) if f.type == _FIXED and i != 0]
        self.joint_names = list(model.names[1:]) + fixed

    # -- links ---------------------------------------------------------------------------
    def _check_link(self, link):
        if link not in self._link_fid:
            raise UnknownNameError("link", link, self.links)
        return self._link_fid[link]

    def joint_of(self, link: str) -> int:
        """Pinocchio joint index that carries ``link`` (0: fixed to the world)."""
        return self.model.frames[self._check_link(link)].parentJoint

    def attach_frame(self, link: str) -> pin.Frame:
        """The (FIXED_)JOINT frame ``link`` hangs from."""
        return self.model.frames[self.model.frames[self._check_link(link)].parentFrame]

    def on_movable_joint(self, link: str) -> bool:
        """True when ``link`` is the child of a movable URDF joint."""
        return self.attach_frame(link).type == _JOINT

    def parent_link(self, link: str) -> str | None:
        """Parent URDF link of ``link``, or None for the root link."""
        i = self._check_link(link)
        pf = self.model.frames[i].parentFrame
        if pf == 0 or pf == i:
            return None
        ppf = self.model.frames[pf].parentFrame
        f = self.model.frames[ppf]
        return f.name if f.type == _BODY and ppf != pf else None

    def child_links(self, link: str) -> list[str]:
        return list(self._children[link])

    def link_in_joint(self, link: str) -> pin.SE3:
        """Placement of the link frame in the frame of its joint."""
        return self.model.frames[self._check_link(link)].placement

    def origin_in_parent_joint(self, link: str) -> np.ndarray:
        """Origin of ``link`` (its URDF joint origin) in its parent link's joint frame (m)."""
        M = self.link_in_joint(link)
        if self.on_movable_joint(link):
            M = self.model.jointPlacements[self.joint_of(link)] * M
        return np.array(M.translation)

    def link_origin(self, link: str) -> np.ndarray:
        """Origin of ``link`` in the frame of its own joint (m)."""
        return np.array(self.link_in_joint(link).translation)

    def child_bodies(self, link: str, is_body) -> list[str]:
        """Descendant links that are bodies, reached through non-body (massless) links."""
        out = []
        for c in self._children[link]:
            if is_body(c):
                out.append(c)
            elif not self.on_movable_joint(c):
                out.extend(self.child_bodies(c, is_body))
        return out

    # -- frames --------------------------------------------------------------------------
    def frame_index(self, name: str) -> int:
        if name not in self._fid:
            raise UnknownNameError("frame", name, self._fid)
        return self._fid[name]

    def frame_link(self, name: str) -> str:
        """The link a frame moves with (a joint frame moves with its child link)."""
        i = self.frame_index(name)
        fr = self.model.frames
        if fr[i].type == _BODY:
            return fr[i].name
        if fr[i].type in (_JOINT, _FIXED):
            for k, f in enumerate(fr):
                if f.type == _BODY and f.parentFrame == i and k != i:
                    return f.name
        while fr[i].type != _BODY and fr[i].parentFrame != i:
            i = fr[i].parentFrame
        return fr[i].name if fr[i].type == _BODY else self.links[0]

    def frame_position(self, name: str) -> np.ndarray:
        """Frame origin in the frame of its joint (m)."""
        return np.array(self.model.frames[self.frame_index(name)].placement.translation)

    def frame_rotation(self, name: str) -> np.ndarray:
        """Frame axes in the frame of its joint."""
        return np.array(self.model.frames[self.frame_index(name)].placement.rotation)
