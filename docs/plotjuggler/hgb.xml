<?xml version="1.0" ?>
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="hgb" containers="1">
   <Container>
    <DockSplitter orientation="-" count="2" sizes="0.5;0.5">
     <DockSplitter orientation="|" count="2" sizes="0.5;0.5">
      <DockArea name="natural frequency (Hz)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0" right="60" bottom="0" top="1"/>
        <limitY/>
        <curve name="/hgb/identification/modes/plot/data[0]" color="#1f77b4"/>
        <curve name="/hgb/identification/modes/plot/data[5]" color="#ff7f0e"/>
        <curve name="/hgb/identification/modes/plot/data[10]" color="#2ca02c"/>
        <curve name="/hgb/identification/modes/plot/data[15]" color="#d62728"/>
        <curve name="/hgb/model/prediction/plot/data[0]" color="#9467bd"/>
        <curve name="/hgb/model/prediction/plot/data[4]" color="#8c564b"/>
        <curve name="/hgb/model/prediction/plot/data[8]" color="#e377c2"/>
        <curve name="/hgb/model/prediction/plot/data[12]" color="#7f7f7f"/>
       </plot>
      </DockArea>
      <DockArea name="damping factor (-)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0" right="60" bottom="0" top="1"/>
        <limitY/>
        <curve name="/hgb/identification/modes/plot/data[2]" color="#1f77b4"/>
        <curve name="/hgb/identification/modes/plot/data[7]" color="#ff7f0e"/>
        <curve name="/hgb/identification/modes/plot/data[12]" color="#2ca02c"/>
        <curve name="/hgb/identification/modes/plot/data[17]" color="#d62728"/>
        <curve name="/hgb/model/prediction/plot/data[2]" color="#9467bd"/>
        <curve name="/hgb/model/prediction/plot/data[6]" color="#8c564b"/>
        <curve name="/hgb/model/prediction/plot/data[10]" color="#e377c2"/>
        <curve name="/hgb/model/prediction/plot/data[14]" color="#7f7f7f"/>
       </plot>
      </DockArea>
     </DockSplitter>
     <DockSplitter orientation="|" count="2" sizes="0.5;0.5">
      <DockArea name="model - identified frequency, relative (-)">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0" right="60" bottom="0" top="1"/>
        <limitY/>
        <curve name="/hgb/comparison/plot/data[2]" color="#1f77b4"/>
        <curve name="/hgb/comparison/plot/data[9]" color="#ff7f0e"/>
        <curve name="/hgb/comparison/plot/data[16]" color="#2ca02c"/>
        <curve name="/hgb/comparison/plot/data[23]" color="#d62728"/>
       </plot>
      </DockArea>
      <DockArea name="probes x, y (m), decimated">
       <plot style="Lines" mode="TimeSeries" flip_x="false" flip_y="false">
        <range left="0" right="60" bottom="0" top="1"/>
        <limitY/>
        <curve name="/hgb/probe/decimated/point/x" color="#1f77b4"/>
        <curve name="/hgb/probe/decimated/point/y" color="#ff7f0e"/>
       </plot>
      </DockArea>
     </DockSplitter>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
</root>
