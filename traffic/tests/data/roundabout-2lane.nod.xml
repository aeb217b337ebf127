<nodes>
<node id="r0" x="25.00" y="0.00" type="priority"/>
<node id="o0" x="180.00" y="0.00" type="priority"/>
<node id="r1" x="0.00" y="25.00" type="priority"/>
<node id="o1" x="0.00" y="180.00" type="priority"/>
<node id="r2" x="-25.00" y="0.00" type="priority"/>
<node id="o2" x="-180.00" y="0.00" type="priority"/>
<node id="r3" x="-0.00" y="-25.00" type="priority"/>
<node id="o3" x="-0.00" y="-180.00" type="priority"/>
</nodes>
