<?xml version="1.0"?>
<robot name="t">
 <link name="a"><collision><origin xyz="0 0 1" rpy="0 0.1 0"/><geometry><cylinder radius="0.2" length="2"/></geometry></collision></link>
 <link name="b"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
 <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 2"/></joint>
</robot>
