<robot name="huge">
  <link name="a">
    <collision>
      <origin xyz="0 0 1e300"/>
      <geometry><sphere radius="1"/></geometry>
    </collision>
  </link>
</robot>
