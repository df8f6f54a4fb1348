<"Ao""s"><?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  @link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <joint name="j2" type="revolute">
    <parent link="<robld link='a'/>
  </linklinkjoint>
</robot>
base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.38966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="tip””””””””””””””””””””””””””””””””””””””š””””””””””””””””””””””””””•””””””””””””””””"/>
1"/>
 "/>
    <axis xyz="5 0 1"/>
    <limit lowerpper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
 1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="0.5 -0.4 0.2"/>
    <!x7s xyz="0 1 1"/>
  </joint>
  <joint name="j6" type="fixed">
    <parent link="lr'>
  <link name='a'/>
 2"/><child link="l6"/>
    <origin xyz="0 0.15 0.05" r†ÂÝÎÑÊÆ079xyz="0 0948966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="tip””””””””””””””””””””””””””””””.15 0.05" rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="tip”””””””””””””””””””””””””””ot name='r<?'>
  <link name='a'/>
  tyop																<rÿÿd<o'>
    <parent link='a'/>
    <child link='a'/>
  </joint>
</robot>
base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.38966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="tip””””””””””””””””””””””””””””””””””””””””””””””””””^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^^”””””””””””””””•””””””ÿd<o'>
    <parent link='a'/>
    <child link='a'/>
  </joint>
</robot>
base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.38966 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l1"/><child link="” 0 0"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l0"/><child link="””””:””””"/>
1"/>
 "/>
    <axis xyz="5 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="continuous">
 1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="0.5 -0.4 0.2"/>
    <ax7s xyz="0 1 1"/>
  </joint>
  <joint name="j6" type="fixed">
    <parent link="lx'>
  <link name='a'/>
 2"/><child link="l3"/>
    rig<oin xyz="0 0.15 0.0ÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÀÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅÅ