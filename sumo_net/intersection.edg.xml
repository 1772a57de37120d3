<?xml version="1.0" encoding="UTF-8"?>
<!-- Edge ids: <from><to>, e.g. S2C enters the junction from the south arm. Lane 0 is the right lane. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="S2C" from="S" to="C" type="arm"/>
    <edge id="C2S" from="C" to="S" type="arm"/>
    <edge id="N2C" from="N" to="C" type="arm"/>
    <edge id="C2N" from="C" to="N" type="arm"/>
    <edge id="E2C" from="E" to="C" type="arm"/>
    <edge id="C2E" from="C" to="E" type="arm"/>
    <edge id="W2C" from="W" to="C" type="arm"/>
    <edge id="C2W" from="C" to="W" type="arm"/>
</edges>
