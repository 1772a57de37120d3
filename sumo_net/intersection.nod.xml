<?xml version="1.0" encoding="UTF-8"?>
<!-- Four-arm intersection (DESIGN §2). World frame: junction centre at (0, 0), x east, y north, metres. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C" x="0.0" y="0.0" type="priority"/>
    <node id="N" x="0.0" y="200.0" type="dead_end"/>
    <node id="S" x="0.0" y="-200.0" type="dead_end"/>
    <node id="E" x="200.0" y="0.0" type="dead_end"/>
    <node id="W" x="-200.0" y="0.0" type="dead_end"/>
</nodes>
