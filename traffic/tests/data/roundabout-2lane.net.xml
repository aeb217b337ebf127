<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-17T14:34:30.670438+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="rb.nod.xml"/>
        <edge-files value="rb.edg.xml"/>
    </input>

    <output>
        <output-file value="roundabout.net.xml"/>
    </output>

    <processing>
        <roundabouts.guess value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="180.00,180.00" convBoundary="0.00,0.00,360.00,360.00" origBoundary="-180.00,-180.00,180.00,180.00" projParameter="!"/>

    <edge id=":r0_0" function="internal">
        <lane id=":r0_0_0" index="0" speed="6.65" length="6.64" shape="211.95,184.80 210.22,185.02 208.79,185.66 207.64,186.75 206.78,188.26"/>
        <lane id=":r0_0_1" index="1" speed="8.18" length="10.43" shape="211.95,181.60 209.24,181.94 206.98,182.96 205.17,184.66 203.82,187.03"/>
    </edge>
    <edge id=":r0_2" function="internal">
        <lane id=":r0_2_0" index="0" speed="6.65" length="6.64" shape="206.78,171.74 207.64,173.25 208.79,174.34 210.22,174.98 211.95,175.20"/>
        <lane id=":r0_2_1" index="1" speed="7.55" length="8.76" shape="206.78,171.74 208.13,174.65 209.45,176.74 210.72,177.98 211.95,178.40"/>
    </edge>
    <edge id=":r0_4" function="internal">
        <lane id=":r0_4_0" index="0" speed="8.33" length="15.98" shape="206.78,171.74 208.55,176.47 209.15,180.00 208.55,183.53 206.78,188.26"/>
        <lane id=":r0_4_1" index="1" speed="8.33" length="15.98" shape="203.82,172.97 205.33,176.99 205.84,180.00 205.33,183.01 203.82,187.03"/>
    </edge>
    <edge id=":r1_0" function="internal">
        <lane id=":r1_0_0" index="0" speed="6.65" length="6.64" shape="175.20,211.95 174.98,210.22 174.34,208.79 173.25,207.64 171.74,206.78"/>
        <lane id=":r1_0_1" index="1" speed="8.18" length="10.43" shape="178.40,211.95 178.06,209.24 177.04,206.98 175.34,205.17 172.97,203.82"/>
    </edge>
    <edge id=":r1_2" function="internal">
        <lane id=":r1_2_0" index="0" speed="6.65" length="6.64" shape="188.26,206.78 186.75,207.64 185.66,208.79 185.02,210.22 184.80,211.95"/>
        <lane id=":r1_2_1" index="1" speed="7.55" length="8.76" shape="188.26,206.78 185.35,208.13 183.26,209.45 182.02,210.72 181.60,211.95"/>
    </edge>
    <edge id=":r1_4" function="internal">
        <lane id=":r1_4_0" index="0" speed="8.33" length="15.98" shape="188.26,206.78 183.53,208.55 180.00,209.15 176.47,208.55 171.74,206.78"/>
        <lane id=":r1_4_1" index="1" speed="8.33" length="15.98" shape="187.03,203.82 183.01,205.33 180.00,205.84 176.99,205.33 172.97,203.82"/>
    </edge>
    <edge id=":r2_0" function="internal">
        <lane id=":r2_0_0" index="0" speed="6.65" length="6.64" shape="153.22,188.26 152.36,186.75 151.21,185.66 149.78,185.02 148.05,184.80"/>
        <lane id=":r2_0_1" index="1" speed="7.55" length="8.76" shape="153.22,188.26 151.87,185.35 150.55,183.26 149.28,182.02 148.05,181.60"/>
    </edge>
    <edge id=":r2_2" function="internal">
        <lane id=":r2_2_0" index="0" speed="8.33" length="15.98" shape="153.22,188.26 151.45,183.53 150.85,180.00 151.45,176.47 153.22,171.74"/>
        <lane id=":r2_2_1" index="1" speed="8.33" length="15.98" shape="156.18,187.03 154.67,183.01 154.16,180.00 154.67,176.99 156.18,172.97"/>
    </edge>
    <edge id=":r2_4" function="internal">
        <lane id=":r2_4_0" index="0" speed="6.65" length="6.64" shape="148.05,175.20 149.78,174.98 151.21,174.34 152.36,173.25 153.22,171.74"/>
        <lane id=":r2_4_1" index="1" speed="8.18" length="10.43" shape="148.05,178.40 150.76,178.06 153.02,177.04 154.83,175.34 156.18,172.97"/>
    </edge>
    <edge id=":r3_0" function="internal">
        <lane id=":r3_0_0" index="0" speed="6.65" length="6.64" shape="184.80,148.05 185.02,149.78 185.66,151.21 186.75,152.36 188.26,153.22"/>
        <lane id=":r3_0_1" index="1" speed="8.18" length="10.43" shape="181.60,148.05 181.94,150.76 182.96,153.02 184.66,154.83 187.03,156.18"/>
    </edge>
    <edge id=":r3_2" function="internal">
        <lane id=":r3_2_0" index="0" speed="6.65" length="6.64" shape="171.74,153.22 173.25,152.36 174.34,151.21 174.98,149.78 175.20,148.05"/>
        <lane id=":r3_2_1" index="1" speed="7.55" length="8.76" shape="171.74,153.22 174.65,151.87 176.74,150.55 177.98,149.28 178.40,148.05"/>
    </edge>
    <edge id=":r3_4" function="internal">
        <lane id=":r3_4_0" index="0" speed="8.33" length="15.98" shape="171.74,153.22 176.47,151.45 180.00,150.85 183.53,151.45 188.26,153.22"/>
        <lane id=":r3_4_1" index="1" speed="8.33" length="15.98" shape="172.97,156.18 176.99,154.67 180.00,154.16 183.01,154.67 187.03,156.18"/>
    </edge>

    <edge id="in0" from="o0" to="r0" priority="-1">
        <lane id="in0_0" index="0" speed="13.89" length="148.05" shape="360.00,184.80 211.95,184.80"/>
        <lane id="in0_1" index="1" speed="13.89" length="148.05" shape="360.00,181.60 211.95,181.60"/>
    </edge>
    <edge id="in1" from="o1" to="r1" priority="-1">
        <lane id="in1_0" index="0" speed="13.89" length="148.05" shape="175.20,360.00 175.20,211.95"/>
        <lane id="in1_1" index="1" speed="13.89" length="148.05" shape="178.40,360.00 178.40,211.95"/>
    </edge>
    <edge id="in2" from="o2" to="r2" priority="-1">
        <lane id="in2_0" index="0" speed="13.89" length="148.05" shape="-0.00,175.20 148.05,175.20"/>
        <lane id="in2_1" index="1" speed="13.89" length="148.05" shape="-0.00,178.40 148.05,178.40"/>
    </edge>
    <edge id="in3" from="o3" to="r3" priority="-1">
        <lane id="in3_0" index="0" speed="13.89" length="148.05" shape="184.80,-0.00 184.80,148.05"/>
        <lane id="in3_1" index="1" speed="13.89" length="148.05" shape="181.60,-0.00 181.60,148.05"/>
    </edge>
    <edge id="out0" from="r0" to="o0" priority="-1">
        <lane id="out0_0" index="0" speed="13.89" length="148.05" shape="211.95,175.20 360.00,175.20"/>
        <lane id="out0_1" index="1" speed="13.89" length="148.05" shape="211.95,178.40 360.00,178.40"/>
    </edge>
    <edge id="out1" from="r1" to="o1" priority="-1">
        <lane id="out1_0" index="0" speed="13.89" length="148.05" shape="184.80,211.95 184.80,360.00"/>
        <lane id="out1_1" index="1" speed="13.89" length="148.05" shape="181.60,211.95 181.60,360.00"/>
    </edge>
    <edge id="out2" from="r2" to="o2" priority="-1">
        <lane id="out2_0" index="0" speed="13.89" length="148.05" shape="148.05,184.80 -0.00,184.80"/>
        <lane id="out2_1" index="1" speed="13.89" length="148.05" shape="148.05,181.60 -0.00,181.60"/>
    </edge>
    <edge id="out3" from="r3" to="o3" priority="-1">
        <lane id="out3_0" index="0" speed="13.89" length="148.05" shape="175.20,148.05 175.20,-0.00"/>
        <lane id="out3_1" index="1" speed="13.89" length="148.05" shape="178.40,148.05 178.40,-0.00"/>
    </edge>
    <edge id="ring0" from="r0" to="r1" priority="-1" shape="205.00,180.00 197.68,197.68 180.00,205.00">
        <lane id="ring0_0" index="0" speed="8.33" length="27.02" shape="206.78,188.26 201.35,201.35 188.26,206.78"/>
        <lane id="ring0_1" index="1" speed="8.33" length="27.02" shape="203.82,187.03 198.90,198.90 187.03,203.82"/>
    </edge>
    <edge id="ring1" from="r1" to="r2" priority="-1" shape="180.00,205.00 162.32,197.68 155.00,180.00">
        <lane id="ring1_0" index="0" speed="8.33" length="27.02" shape="171.74,206.78 158.65,201.35 153.22,188.26"/>
        <lane id="ring1_1" index="1" speed="8.33" length="27.02" shape="172.97,203.82 161.10,198.90 156.18,187.03"/>
    </edge>
    <edge id="ring2" from="r2" to="r3" priority="-1" shape="155.00,180.00 162.32,162.32 180.00,155.00">
        <lane id="ring2_0" index="0" speed="8.33" length="27.02" shape="153.22,171.74 158.65,158.65 171.74,153.22"/>
        <lane id="ring2_1" index="1" speed="8.33" length="27.02" shape="156.18,172.97 161.10,161.10 172.97,156.18"/>
    </edge>
    <edge id="ring3" from="r3" to="r0" priority="-1" shape="180.00,155.00 197.68,162.32 205.00,180.00">
        <lane id="ring3_0" index="0" speed="8.33" length="27.02" shape="188.26,153.22 201.35,158.65 206.78,171.74"/>
        <lane id="ring3_1" index="1" speed="8.33" length="27.02" shape="187.03,156.18 198.90,161.10 203.82,172.97"/>
    </edge>

    <junction id="o0" type="dead_end" x="360.00" y="180.00" incLanes="out0_0 out0_1" intLanes="" shape="360.00,180.00 360.00,173.60 360.00,180.00"/>
    <junction id="o1" type="dead_end" x="180.00" y="360.00" incLanes="out1_0 out1_1" intLanes="" shape="180.00,360.00 186.40,360.00 180.00,360.00"/>
    <junction id="o2" type="dead_end" x="0.00" y="180.00" incLanes="out2_0 out2_1" intLanes="" shape="-0.00,180.00 -0.00,186.40 -0.00,180.00"/>
    <junction id="o3" type="dead_end" x="180.00" y="0.00" incLanes="out3_0 out3_1" intLanes="" shape="180.00,-0.00 173.60,-0.00 180.00,-0.00"/>
    <junction id="r0" type="priority" x="205.00" y="180.00" incLanes="in0_0 in0_1 ring3_0 ring3_1" intLanes=":r0_0_0 :r0_0_1 :r0_2_0 :r0_2_1 :r0_4_0 :r0_4_1" shape="211.95,186.40 211.95,173.60 210.35,173.33 209.69,172.98 209.12,172.50 208.64,171.88 208.25,171.13 202.34,173.58 203.36,176.18 203.98,178.23 204.18,180.00 203.98,181.77 203.36,183.82 202.34,186.42 208.25,188.87 209.12,187.50 209.69,187.02 210.35,186.67 211.11,186.47">
        <request index="0" response="010000" foes="010000" cont="0"/>
        <request index="1" response="110000" foes="110000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000000" foes="000000" cont="0"/>
        <request index="4" response="000000" foes="000011" cont="0"/>
        <request index="5" response="000000" foes="000010" cont="0"/>
    </junction>
    <junction id="r1" type="priority" x="180.00" y="205.00" incLanes="in1_0 in1_1 ring0_0 ring0_1" intLanes=":r1_0_0 :r1_0_1 :r1_2_0 :r1_2_1 :r1_4_0 :r1_4_1" shape="173.60,211.95 186.40,211.95 186.67,210.35 187.02,209.69 187.50,209.12 188.12,208.64 188.87,208.25 186.42,202.34 183.82,203.36 181.77,203.98 180.00,204.18 178.23,203.98 176.18,203.36 173.58,202.34 171.13,208.25 172.50,209.12 172.98,209.69 173.33,210.35 173.53,211.11">
        <request index="0" response="010000" foes="010000" cont="0"/>
        <request index="1" response="110000" foes="110000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000000" foes="000000" cont="0"/>
        <request index="4" response="000000" foes="000011" cont="0"/>
        <request index="5" response="000000" foes="000010" cont="0"/>
    </junction>
    <junction id="r2" type="priority" x="155.00" y="180.00" incLanes="ring1_0 ring1_1 in2_0 in2_1" intLanes=":r2_0_0 :r2_0_1 :r2_2_0 :r2_2_1 :r2_4_0 :r2_4_1" shape="151.75,188.87 157.66,186.42 156.64,183.82 156.02,181.77 155.82,180.00 156.02,178.23 156.64,176.18 157.66,173.58 151.75,171.13 150.88,172.50 150.31,172.98 149.65,173.33 148.89,173.53 148.05,173.60 148.05,186.40 149.65,186.67 150.31,187.02 150.88,187.50 151.36,188.12">
        <request index="0" response="000000" foes="000000" cont="0"/>
        <request index="1" response="000000" foes="000000" cont="0"/>
        <request index="2" response="000000" foes="110000" cont="0"/>
        <request index="3" response="000000" foes="100000" cont="0"/>
        <request index="4" response="000100" foes="000100" cont="0"/>
        <request index="5" response="001100" foes="001100" cont="0"/>
    </junction>
    <junction id="r3" type="priority" x="180.00" y="155.00" incLanes="in3_0 in3_1 ring2_0 ring2_1" intLanes=":r3_0_0 :r3_0_1 :r3_2_0 :r3_2_1 :r3_4_0 :r3_4_1" shape="186.42,157.66 188.87,151.75 187.50,150.88 187.02,150.31 186.67,149.65 186.47,148.89 186.40,148.05 173.60,148.05 173.33,149.65 172.98,150.31 172.50,150.88 171.88,151.36 171.13,151.75 173.58,157.66 176.18,156.64 178.23,156.02 180.00,155.82 181.77,156.02 183.82,156.64">
        <request index="0" response="010000" foes="010000" cont="0"/>
        <request index="1" response="110000" foes="110000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000000" foes="000000" cont="0"/>
        <request index="4" response="000000" foes="000011" cont="0"/>
        <request index="5" response="000000" foes="000010" cont="0"/>
    </junction>

    <connection from="in0" to="ring0" fromLane="0" toLane="0" via=":r0_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in0" to="ring0" fromLane="1" toLane="1" via=":r0_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="in1" to="ring1" fromLane="0" toLane="0" via=":r1_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in1" to="ring1" fromLane="1" toLane="1" via=":r1_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="in2" to="ring2" fromLane="0" toLane="0" via=":r2_4_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in2" to="ring2" fromLane="1" toLane="1" via=":r2_4_1" dir="r" state="m" visibility="9.00"/>
    <connection from="in3" to="ring3" fromLane="0" toLane="0" via=":r3_0_0" dir="r" state="m" visibility="9.00"/>
    <connection from="in3" to="ring3" fromLane="1" toLane="1" via=":r3_0_1" dir="r" state="m" visibility="9.00"/>
    <connection from="ring0" to="out1" fromLane="0" toLane="0" via=":r1_2_0" dir="r" state="M"/>
    <connection from="ring0" to="out1" fromLane="0" toLane="1" via=":r1_2_1" dir="r" state="M"/>
    <connection from="ring0" to="ring1" fromLane="0" toLane="0" via=":r1_4_0" dir="s" state="M"/>
    <connection from="ring0" to="ring1" fromLane="1" toLane="1" via=":r1_4_1" dir="s" state="M"/>
    <connection from="ring1" to="out2" fromLane="0" toLane="0" via=":r2_0_0" dir="r" state="M"/>
    <connection from="ring1" to="out2" fromLane="0" toLane="1" via=":r2_0_1" dir="r" state="M"/>
    <connection from="ring1" to="ring2" fromLane="0" toLane="0" via=":r2_2_0" dir="s" state="M"/>
    <connection from="ring1" to="ring2" fromLane="1" toLane="1" via=":r2_2_1" dir="s" state="M"/>
    <connection from="ring2" to="out3" fromLane="0" toLane="0" via=":r3_2_0" dir="r" state="M"/>
    <connection from="ring2" to="out3" fromLane="0" toLane="1" via=":r3_2_1" dir="r" state="M"/>
    <connection from="ring2" to="ring3" fromLane="0" toLane="0" via=":r3_4_0" dir="s" state="M"/>
    <connection from="ring2" to="ring3" fromLane="1" toLane="1" via=":r3_4_1" dir="s" state="M"/>
    <connection from="ring3" to="out0" fromLane="0" toLane="0" via=":r0_2_0" dir="r" state="M"/>
    <connection from="ring3" to="out0" fromLane="0" toLane="1" via=":r0_2_1" dir="r" state="M"/>
    <connection from="ring3" to="ring0" fromLane="0" toLane="0" via=":r0_4_0" dir="s" state="M"/>
    <connection from="ring3" to="ring0" fromLane="1" toLane="1" via=":r0_4_1" dir="s" state="M"/>

    <connection from=":r0_0" to="ring0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r0_0" to="ring0" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r0_2" to="out0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r0_2" to="out0" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r0_4" to="ring0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r0_4" to="ring0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r1_0" to="ring1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r1_0" to="ring1" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r1_2" to="out1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r1_2" to="out1" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r1_4" to="ring1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r1_4" to="ring1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r2_0" to="out2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r2_0" to="out2" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r2_2" to="ring2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r2_2" to="ring2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":r2_4" to="ring2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r2_4" to="ring2" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r3_0" to="ring3" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r3_0" to="ring3" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r3_2" to="out3" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":r3_2" to="out3" fromLane="1" toLane="1" dir="r" state="M"/>
    <connection from=":r3_4" to="ring3" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":r3_4" to="ring3" fromLane="1" toLane="1" dir="s" state="M"/>

    <roundabout nodes="r0 r1 r2 r3" edges="ring0 ring1 ring2 ring3"/>

</net>
