<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="1e200 1e200 0"/><mimic joint="j1" multiplier="1" offset="0.5"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
