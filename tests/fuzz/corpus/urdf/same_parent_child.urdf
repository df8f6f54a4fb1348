<robot name='r'>
  <link name='a'/>
  <joint name='loop' type='fixed'>
    <parent link='a'/>
    <child link='a'/>
  </joint>
</robot>
