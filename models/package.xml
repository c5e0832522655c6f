<?xml version="1.0"?>
<package format="2">
  <name>assistive_drake</name>
  <version>0.1.0</version>
  <description>
    Robot and scene models of assistive_drake (SDFormat 1.9), resolved as
    package://assistive_drake/&lt;file&gt;.sdf. The SDF files are written by
    tools/generate_models.py.
  </description>
  <maintainer email="assistive_drake@example.com">assistive_drake maintainers</maintainer>
  <license>BSD-3-Clause</license>
</package>
