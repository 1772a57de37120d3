<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13T19:45:28.936514+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="intersection.nod.xml"/>
        <edge-files value="intersection.edg.xml"/>
        <connection-files value="intersection.con.xml"/>
        <type-files value="intersection.typ.xml"/>
    </input>

    <output>
        <output-file value="intersection.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <processing>
        <offset.disable-normalization value="true"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
        <junctions.corner-detail value="5"/>
        <junctions.internal-link-detail value="20"/>
    </junctions>

    <report>
        <xml-validation value="never"/>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" junctionLinkDetail="20" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <type id="arm" priority="1" numLanes="2" speed="13.89" width="3.50"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.63" length="9.33" width="3.50" shape="-5.25,11.00 -5.27,10.41 -5.31,9.85 -5.39,9.33 -5.50,8.83 -5.65,8.37 -5.82,7.94 -6.03,7.54 -6.27,7.18 -6.54,6.84 -6.84,6.54 -7.18,6.27 -7.54,6.03 -7.94,5.82 -8.37,5.65 -8.83,5.50 -9.33,5.39 -9.85,5.31 -10.41,5.27 -11.00,5.25"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="22.00" width="3.50" shape="-5.25,11.00 -5.25,-11.00"/>
        <lane id=":C_1_1" index="1" speed="13.89" length="22.00" width="3.50" shape="-1.75,11.00 -1.75,-11.00"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="9.58" length="5.69" width="3.50" shape="-1.75,11.00 -1.71,9.69 -1.61,8.46 -1.43,7.29 -1.18,6.20 -0.94,5.39"/>
    </edge>
    <edge id=":C_16" function="internal">
        <lane id=":C_16_0" index="0" speed="9.58" length="15.00" width="3.50" shape="-0.94,5.39 -0.87,5.17 -0.48,4.22 -0.02,3.34 0.51,2.52 1.11,1.78 1.78,1.11 2.52,0.51 3.34,-0.02 4.22,-0.48 5.17,-0.87 6.20,-1.18 7.29,-1.43 8.46,-1.61 9.69,-1.71 11.00,-1.75"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="13.89" length="22.00" width="3.50" shape="11.00,5.25 -11.00,5.25"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="10.48" length="24.97" width="3.50" shape="11.00,5.25 9.78,5.18 8.56,4.98 7.34,4.65 6.13,4.20 4.93,3.64 3.76,2.98 2.63,2.23 1.54,1.39 0.50,0.48 -0.48,-0.50 -1.39,-1.54 -2.23,-2.63 -2.98,-3.76 -3.64,-4.93 -4.20,-6.13 -4.65,-7.34 -4.98,-8.56 -5.18,-9.78 -5.25,-11.00"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" speed="8.24" length="15.01" width="3.50" shape="11.00,1.75 10.05,1.78 9.16,1.85 8.31,1.98 7.52,2.16 6.77,2.39 6.08,2.67 5.44,3.01 4.85,3.39 4.31,3.83 3.83,4.31 3.39,4.85 3.01,5.44 2.67,6.08 2.39,6.77 2.16,7.52 1.98,8.31 1.85,9.16 1.78,10.05 1.75,11.00"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="13.89" length="22.00" width="3.50" shape="11.00,1.75 -11.00,1.75"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="6.63" length="9.33" width="3.50" shape="5.25,-11.00 5.27,-10.41 5.31,-9.85 5.39,-9.33 5.50,-8.83 5.65,-8.37 5.82,-7.94 6.03,-7.54 6.27,-7.18 6.54,-6.84 6.84,-6.54 7.18,-6.27 7.54,-6.03 7.94,-5.82 8.37,-5.65 8.83,-5.50 9.33,-5.39 9.85,-5.31 10.41,-5.27 11.00,-5.25"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="13.89" length="22.00" width="3.50" shape="5.25,-11.00 5.25,11.00"/>
        <lane id=":C_9_1" index="1" speed="13.89" length="22.00" width="3.50" shape="1.75,-11.00 1.75,11.00"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.58" length="5.69" width="3.50" shape="1.75,-11.00 1.71,-9.69 1.61,-8.46 1.43,-7.29 1.18,-6.20 0.94,-5.39"/>
    </edge>
    <edge id=":C_17" function="internal">
        <lane id=":C_17_0" index="0" speed="9.58" length="15.00" width="3.50" shape="0.94,-5.39 0.87,-5.17 0.48,-4.22 0.02,-3.34 -0.51,-2.52 -1.11,-1.78 -1.78,-1.11 -2.52,-0.51 -3.34,0.02 -4.22,0.48 -5.17,0.87 -6.20,1.18 -7.29,1.43 -8.46,1.61 -9.69,1.71 -11.00,1.75"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" speed="13.89" length="22.00" width="3.50" shape="-11.00,-5.25 11.00,-5.25"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="10.48" length="24.97" width="3.50" shape="-11.00,-5.25 -9.78,-5.18 -8.56,-4.98 -7.34,-4.65 -6.13,-4.20 -4.93,-3.64 -3.76,-2.98 -2.63,-2.23 -1.54,-1.39 -0.50,-0.48 0.48,0.50 1.39,1.54 2.23,2.63 2.98,3.76 3.64,4.93 4.20,6.13 4.65,7.34 4.98,8.56 5.18,9.78 5.25,11.00"/>
    </edge>
    <edge id=":C_14" function="internal">
        <lane id=":C_14_0" index="0" speed="8.24" length="15.01" width="3.50" shape="-11.00,-1.75 -10.05,-1.78 -9.16,-1.85 -8.31,-1.98 -7.52,-2.16 -6.77,-2.39 -6.08,-2.67 -5.44,-3.01 -4.85,-3.39 -4.31,-3.83 -3.83,-4.31 -3.39,-4.85 -3.01,-5.44 -2.67,-6.08 -2.39,-6.77 -2.16,-7.52 -1.98,-8.31 -1.85,-9.16 -1.78,-10.05 -1.75,-11.00"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="13.89" length="22.00" width="3.50" shape="-11.00,-1.75 11.00,-1.75"/>
    </edge>

    <edge id="C2E" from="C" to="E" priority="1" type="arm">
        <lane id="C2E_0" index="0" speed="13.89" length="189.00" width="3.50" shape="11.00,-5.25 200.00,-5.25"/>
        <lane id="C2E_1" index="1" speed="13.89" length="189.00" width="3.50" shape="11.00,-1.75 200.00,-1.75"/>
    </edge>
    <edge id="C2N" from="C" to="N" priority="1" type="arm">
        <lane id="C2N_0" index="0" speed="13.89" length="189.00" width="3.50" shape="5.25,11.00 5.25,200.00"/>
        <lane id="C2N_1" index="1" speed="13.89" length="189.00" width="3.50" shape="1.75,11.00 1.75,200.00"/>
    </edge>
    <edge id="C2S" from="C" to="S" priority="1" type="arm">
        <lane id="C2S_0" index="0" speed="13.89" length="189.00" width="3.50" shape="-5.25,-11.00 -5.25,-200.00"/>
        <lane id="C2S_1" index="1" speed="13.89" length="189.00" width="3.50" shape="-1.75,-11.00 -1.75,-200.00"/>
    </edge>
    <edge id="C2W" from="C" to="W" priority="1" type="arm">
        <lane id="C2W_0" index="0" speed="13.89" length="189.00" width="3.50" shape="-11.00,5.25 -200.00,5.25"/>
        <lane id="C2W_1" index="1" speed="13.89" length="189.00" width="3.50" shape="-11.00,1.75 -200.00,1.75"/>
    </edge>
    <edge id="E2C" from="E" to="C" priority="1" type="arm">
        <lane id="E2C_0" index="0" speed="13.89" length="189.00" width="3.50" shape="200.00,5.25 11.00,5.25"/>
        <lane id="E2C_1" index="1" speed="13.89" length="189.00" width="3.50" shape="200.00,1.75 11.00,1.75"/>
    </edge>
    <edge id="N2C" from="N" to="C" priority="1" type="arm">
        <lane id="N2C_0" index="0" speed="13.89" length="189.00" width="3.50" shape="-5.25,200.00 -5.25,11.00"/>
        <lane id="N2C_1" index="1" speed="13.89" length="189.00" width="3.50" shape="-1.75,200.00 -1.75,11.00"/>
    </edge>
    <edge id="S2C" from="S" to="C" priority="1" type="arm">
        <lane id="S2C_0" index="0" speed="13.89" length="189.00" width="3.50" shape="5.25,-200.00 5.25,-11.00"/>
        <lane id="S2C_1" index="1" speed="13.89" length="189.00" width="3.50" shape="1.75,-200.00 1.75,-11.00"/>
    </edge>
    <edge id="W2C" from="W" to="C" priority="1" type="arm">
        <lane id="W2C_0" index="0" speed="13.89" length="189.00" width="3.50" shape="-200.00,-5.25 -11.00,-5.25"/>
        <lane id="W2C_1" index="1" speed="13.89" length="189.00" width="3.50" shape="-200.00,-1.75 -11.00,-1.75"/>
    </edge>

    <junction id="C" type="priority" x="0.00" y="0.00" incLanes="N2C_0 N2C_1 E2C_0 E2C_1 S2C_0 S2C_1 W2C_0 W2C_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_16_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_9_1 :C_17_0 :C_12_0 :C_13_0 :C_14_0 :C_15_0" shape="-7.00,11.00 7.00,11.00 7.44,8.78 8.00,8.00 8.78,7.44 9.78,7.11 11.00,7.00 11.00,-7.00 8.78,-7.44 8.00,-8.00 7.44,-8.78 7.11,-9.78 7.00,-11.00 -7.00,-11.00 -7.44,-8.78 -8.00,-8.00 -8.78,-7.44 -9.78,-7.11 -11.00,-7.00 -11.00,7.00 -8.78,7.44 -8.00,8.00 -7.44,8.78 -7.11,9.78">
        <request index="0"  response="0000000000000000" foes="0000000010010000" cont="0"/>
        <request index="1"  response="0000000000000000" foes="1111100010110000" cont="0"/>
        <request index="2"  response="0000000000000000" foes="1111100010110000" cont="0"/>
        <request index="3"  response="0000011000000000" foes="1011011010110000" cont="1"/>
        <request index="4"  response="0000111000001111" foes="0010111001001111" cont="0"/>
        <request index="5"  response="1111111010001110" foes="1111111011001110" cont="0"/>
        <request index="6"  response="0000011000110000" foes="0010011000110000" cont="0"/>
        <request index="7"  response="0000111000001111" foes="0010111000101111" cont="0"/>
        <request index="8"  response="0000000000000000" foes="1001000000000000" cont="0"/>
        <request index="9"  response="0000000000000000" foes="1011000011111000" cont="0"/>
        <request index="10" response="0000000000000000" foes="1011000011111000" cont="0"/>
        <request index="11" response="0000000000000110" foes="1011000010110110" cont="1"/>
        <request index="12" response="0000111100001110" foes="0100111100101110" cont="0"/>
        <request index="13" response="1000111011011110" foes="1100111011111110" cont="0"/>
        <request index="14" response="0011000000000110" foes="0011000000100110" cont="0"/>
        <request index="15" response="0000111100001110" foes="0010111100101110" cont="0"/>
    </junction>
    <junction id="E" type="dead_end" x="200.00" y="0.00" incLanes="C2E_0 C2E_1" intLanes="" shape="200.00,0.00 200.00,-7.00 200.00,0.00"/>
    <junction id="N" type="dead_end" x="0.00" y="200.00" incLanes="C2N_0 C2N_1" intLanes="" shape="0.00,200.00 7.00,200.00 0.00,200.00"/>
    <junction id="S" type="dead_end" x="0.00" y="-200.00" incLanes="C2S_0 C2S_1" intLanes="" shape="0.00,-200.00 -7.00,-200.00 0.00,-200.00"/>
    <junction id="W" type="dead_end" x="-200.00" y="0.00" incLanes="C2W_0 C2W_1" intLanes="" shape="-200.00,0.00 -200.00,7.00 -200.00,0.00"/>

    <junction id=":C_16_0" type="internal" x="-0.94" y="5.39" incLanes=":C_3_0 S2C_0 S2C_1" intLanes=":C_4_0 :C_5_0 :C_7_0 :C_8_0 :C_9_0 :C_9_1 :C_12_0 :C_13_0 :C_15_0"/>
    <junction id=":C_17_0" type="internal" x="0.94" y="-5.39" incLanes=":C_11_0 N2C_0 N2C_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_4_0 :C_5_0 :C_7_0 :C_12_0 :C_13_0 :C_15_0"/>

    <connection from="E2C" to="C2W" fromLane="0" toLane="0" via=":C_4_0" dir="s" state="m"/>
    <connection from="E2C" to="C2S" fromLane="0" toLane="0" via=":C_5_0" dir="l" state="m"/>
    <connection from="E2C" to="C2N" fromLane="1" toLane="1" via=":C_6_0" dir="r" state="m"/>
    <connection from="E2C" to="C2W" fromLane="1" toLane="1" via=":C_7_0" dir="s" state="m"/>
    <connection from="N2C" to="C2W" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="M"/>
    <connection from="N2C" to="C2S" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="M"/>
    <connection from="N2C" to="C2S" fromLane="1" toLane="1" via=":C_1_1" dir="s" state="M"/>
    <connection from="N2C" to="C2E" fromLane="1" toLane="1" via=":C_3_0" dir="l" state="m"/>
    <connection from="S2C" to="C2E" fromLane="0" toLane="0" via=":C_8_0" dir="r" state="M"/>
    <connection from="S2C" to="C2N" fromLane="0" toLane="0" via=":C_9_0" dir="s" state="M"/>
    <connection from="S2C" to="C2N" fromLane="1" toLane="1" via=":C_9_1" dir="s" state="M"/>
    <connection from="S2C" to="C2W" fromLane="1" toLane="1" via=":C_11_0" dir="l" state="m"/>
    <connection from="W2C" to="C2E" fromLane="0" toLane="0" via=":C_12_0" dir="s" state="m"/>
    <connection from="W2C" to="C2N" fromLane="0" toLane="0" via=":C_13_0" dir="l" state="m"/>
    <connection from="W2C" to="C2S" fromLane="1" toLane="1" via=":C_14_0" dir="r" state="m"/>
    <connection from="W2C" to="C2E" fromLane="1" toLane="1" via=":C_15_0" dir="s" state="m"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_3" to="C2E" fromLane="0" toLane="1" via=":C_16_0" dir="l" state="m"/>
    <connection from=":C_16" to="C2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_4" to="C2W" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="C2S" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_6" to="C2N" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_7" to="C2W" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_8" to="C2E" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_9" to="C2N" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="C2N" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_11" to="C2W" fromLane="0" toLane="1" via=":C_17_0" dir="l" state="m"/>
    <connection from=":C_17" to="C2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_12" to="C2E" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_13" to="C2N" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":C_14" to="C2S" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_15" to="C2E" fromLane="0" toLane="1" dir="s" state="M"/>

</net>
