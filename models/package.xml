<?xml version="1.0"?>
<package format="2">
  <name>usar</name>
  <version>0.1.0</version>
  <description>The robot model of the MAXQ USAR project: the Pioneer 3-AT (p3at.sdf). The worlds' victims, decoys, furniture and rubble are generated into each world's SDF by worlds/sdf.py.</description>
  <maintainer email="dev@example.invalid">usar-maxq developers</maintainer>
  <license>BSD-3-Clause</license>
</package>
