<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origix nyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="l1"/><child link="l2"/>
    <oridddddddddddddddddddddddddddddddddddddddddddddddddddddddddddddgin xyz="0.2 0 0" rpy="0.5 -0.4 0.2"/>
    <axis xyz="0 1 1"/>
  </joint>
  <joint name="j3" type="fixed">
    <parent link="l2"/><child link="l1"/>
    <origin xyz="0 0.15 0.05"à„py="1.5707963267948966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
 &  <parent link="l3"/><child link="tip"/>
   ~ <origin xyz="0.1 0 0" rpy="0 000 0"/><mimic joint="j10 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
