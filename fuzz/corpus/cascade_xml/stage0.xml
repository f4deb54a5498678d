<?xml version="1.0"?>
<opencv_storage>
<stage0>
  <maxWeakCount>3</maxWeakCount>
  <stageThreshold>-1.0565927028656006e+00</stageThreshold>
  <weakClassifiers>
    <_>
      <internalNodes>
        0 -1 2470 3.8345119357109070e-01</internalNodes>
      <leafValues>
        -9.0403068065643311e-01 9.6506547927856445e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 4623 -1.2876324355602264e-01</internalNodes>
      <leafValues>
        8.5070556402206421e-01 -7.6395493745803833e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 6760 5.4680589586496353e-02</internalNodes>
      <leafValues>
        -7.5433552265167236e-01 6.1140352487564087e-01</leafValues></_></weakClassifiers></stage0>
</opencv_storage>
