<robot name="t"><link name="a"><collision><geometry><cylinder radius="1e400" length="1"/></geometry></collision></link></robot>
