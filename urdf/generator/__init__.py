"""Modules of the PKM generator ``urdf/make_pkms.py`` (repository tooling, not in the wheel).

- ``linalg``: rotations, planar elbow, roll-pitch-yaw / xyz angles, exact number writing;
- ``model``: the URDF objects (``Link``, ``Joint``, ``Loop``, ``Parts``) and ``Mechanism``;
- ``solids``: materials' densities and the tube, box, disc, shaft and sphere links;
- ``urdf_writer`` and ``toml_writer``: the text of the URDF (``pkm:`` extension) and TOML files;
- ``pose_solver``: Gauss-Newton on closure + task, and ``build`` (the named poses);
- ``schoenflies_legs`` and ``schoenflies``: the 3T1R machine's legs (dimensions ``S3``), and
  its base, platform, comment and assembly (shipped and pinwheel variant);
- ``five_bar``, ``delta``: one module per robot (dimensions and builders);
- ``checks``: conditioning and workspace paths (``--check``);
- ``driver``: writing and reading back the files, and the command line.
"""
