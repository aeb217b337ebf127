<edges>
<edge id="ring0" from="r0" to="r1" numLanes="2" speed="8.33" shape="25.00,0.00 17.68,17.68 0.00,25.00"/>
<edge id="in0" from="o0" to="r0" numLanes="2" speed="13.89"/>
<edge id="out0" from="r0" to="o0" numLanes="2" speed="13.89"/>
<edge id="ring1" from="r1" to="r2" numLanes="2" speed="8.33" shape="0.00,25.00 -17.68,17.68 -25.00,0.00"/>
<edge id="in1" from="o1" to="r1" numLanes="2" speed="13.89"/>
<edge id="out1" from="r1" to="o1" numLanes="2" speed="13.89"/>
<edge id="ring2" from="r2" to="r3" numLanes="2" speed="8.33" shape="-25.00,0.00 -17.68,-17.68 -0.00,-25.00"/>
<edge id="in2" from="o2" to="r2" numLanes="2" speed="13.89"/>
<edge id="out2" from="r2" to="o2" numLanes="2" speed="13.89"/>
<edge id="ring3" from="r3" to="r0" numLanes="2" speed="8.33" shape="-0.00,-25.00 17.68,-17.68 25.00,0.00"/>
<edge id="in3" from="o3" to="r3" numLanes="2" speed="13.89"/>
<edge id="out3" from="r3" to="o3" numLanes="2" speed="13.89"/>
</edges>
