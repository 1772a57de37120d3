<?xml version="1.0" encoding="UTF-8"?>
<!-- Two lanes per direction, 3.5 m lanes, 50 km/h urban arms. -->
<types xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/types_file.xsd">
    <type id="arm" numLanes="2" speed="13.89" width="3.5" priority="1"/>
</types>
