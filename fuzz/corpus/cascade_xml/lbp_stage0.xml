<?xml version="1.0"?>
<opencv_storage>
<stage0>
  <maxWeakCount>1</maxWeakCount>
  <stageThreshold>9.3235713243484497e-01</stageThreshold>
  <weakClassifiers>
    <_>
      <internalNodes>
        0 -1 2484 -112068353 -888220793 -620720075 -27120191 -895249885
        -1689026551 -69107657 -71579925</internalNodes>
      <leafValues>
        -1. 9.3236714601516724e-01</leafValues></_></weakClassifiers></stage0>
</opencv_storage>
