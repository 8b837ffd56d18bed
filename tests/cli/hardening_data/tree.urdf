<?xml version="1.0"?>
<!-- A two-link tree: trunk and one branch (tests/cli/hardening.sh). -->
<robot name="tree">
  <link name="trunk">
    <collision><origin xyz="0 0 2"/><geometry><cylinder radius="0.2" length="4"/></geometry></collision>
  </link>
  <link name="branch">
    <collision><geometry><sphere radius="0.5"/></geometry></collision>
  </link>
  <joint name="j" type="fixed"><parent link="trunk"/><child link="branch"/><origin xyz="0 0 4"/></joint>
</robot>
