<?xml version='1.0' encoding='UTF-8'?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <EndTime>45.0</EndTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="crane" source="../../dist/standalone/ElasticDualTrolleyCrane.fmu" />
    <Simulator name="controller" source="../../dist/standalone/AntiSwayController.fmu">
      <InitialValues>
        <InitialValue variable="mode">
          <Integer value="1" />
        </InitialValue>
        <InitialValue variable="target.y">
          <Real value="6.0" />
        </InitialValue>
        <InitialValue variable="target.x">
          <Real value="4.0" />
        </InitialValue>
        <InitialValue variable="limit.aGirder">
          <Real value="0.1" />
        </InitialValue>
        <InitialValue variable="limit.vGirder">
          <Real value="0.5" />
        </InitialValue>
        <InitialValue variable="limit.aTrolley">
          <Real value="0.1" />
        </InitialValue>
        <InitialValue variable="limit.vTrolley">
          <Real value="0.5" />
        </InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="crane" name="girder.y" />
      <Variable simulator="controller" name="girder.y" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="girder.speed" />
      <Variable simulator="controller" name="girder.speed" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="trolley1.x" />
      <Variable simulator="controller" name="trolley1.x" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="trolley1.speed" />
      <Variable simulator="controller" name="trolley1.speed" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="trolley2.x" />
      <Variable simulator="controller" name="trolley2.x" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="trolley2.speed" />
      <Variable simulator="controller" name="trolley2.speed" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope1.thetaX" />
      <Variable simulator="controller" name="rope1.thetaX" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope1.thetaY" />
      <Variable simulator="controller" name="rope1.thetaY" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope2.thetaX" />
      <Variable simulator="controller" name="rope2.thetaX" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope2.thetaY" />
      <Variable simulator="controller" name="rope2.thetaY" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope1.thetaXRate" />
      <Variable simulator="controller" name="rope1.thetaXRate" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope1.thetaYRate" />
      <Variable simulator="controller" name="rope1.thetaYRate" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope2.thetaXRate" />
      <Variable simulator="controller" name="rope2.thetaXRate" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="crane" name="rope2.thetaYRate" />
      <Variable simulator="controller" name="rope2.thetaYRate" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller" name="girder.a" />
      <Variable simulator="crane" name="girder.a" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller" name="trolley1.a" />
      <Variable simulator="crane" name="trolley1.a" />
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="controller" name="trolley2.a" />
      <Variable simulator="crane" name="trolley2.a" />
    </VariableConnection>
  </Connections>
</OspSystemStructure>
