<robot name='r'><!-- c --><link name='a'><visual><geometry><box size='1 1 1'/></geometry></visual></link><![CDATA[ x ]]></robot>
