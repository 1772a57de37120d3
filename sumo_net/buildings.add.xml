<?xml version="1.0" encoding="UTF-8"?>
<!-- Off-road area ("buildings") at the four corners, 2.5 m back from the road edge (road edge at |x|,|y| = 7 m).
     sumo-gui draws these; hmp's off-road test uses the drivable area itself (lanes + junction shape),
     so anything outside the asphalt counts as a collision with buildings (DESIGN §3). -->
<additional xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/additional_file.xsd">
    <poly id="building_NE" type="building" color="180,170,160" fill="1" layer="-1" shape="9.50,9.50 9.50,200.00 200.00,200.00 200.00,9.50"/>
    <poly id="building_NW" type="building" color="180,170,160" fill="1" layer="-1" shape="-9.50,9.50 -200.00,9.50 -200.00,200.00 -9.50,200.00"/>
    <poly id="building_SW" type="building" color="180,170,160" fill="1" layer="-1" shape="-9.50,-9.50 -9.50,-200.00 -200.00,-200.00 -200.00,-9.50"/>
    <poly id="building_SE" type="building" color="180,170,160" fill="1" layer="-1" shape="9.50,-9.50 200.00,-9.50 200.00,-200.00 9.50,-200.00"/>
</additional>
