<?xml version="1.0" encoding="UTF-8"?>
<!-- Explicit lane connections, so the host's left turn (S2C_1 -> C2W_1) and the oncoming through lane
     (N2C_1 -> C2S_1) do not depend on netconvert's heuristics. Right lane: right turn and straight;
     left lane: straight and left. No U-turn connections (subtask 3 is a scripted path). -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="S2C" to="C2E" fromLane="0" toLane="0"/>
    <connection from="S2C" to="C2N" fromLane="0" toLane="0"/>
    <connection from="S2C" to="C2N" fromLane="1" toLane="1"/>
    <connection from="S2C" to="C2W" fromLane="1" toLane="1"/>

    <connection from="N2C" to="C2W" fromLane="0" toLane="0"/>
    <connection from="N2C" to="C2S" fromLane="0" toLane="0"/>
    <connection from="N2C" to="C2S" fromLane="1" toLane="1"/>
    <connection from="N2C" to="C2E" fromLane="1" toLane="1"/>

    <connection from="E2C" to="C2S" fromLane="0" toLane="0"/>
    <connection from="E2C" to="C2W" fromLane="0" toLane="0"/>
    <connection from="E2C" to="C2W" fromLane="1" toLane="1"/>
    <connection from="E2C" to="C2N" fromLane="1" toLane="1"/>

    <connection from="W2C" to="C2N" fromLane="0" toLane="0"/>
    <connection from="W2C" to="C2E" fromLane="0" toLane="0"/>
    <connection from="W2C" to="C2E" fromLane="1" toLane="1"/>
    <connection from="W2C" to="C2S" fromLane="1" toLane="1"/>
</connections>
