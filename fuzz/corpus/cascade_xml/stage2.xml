<?xml version="1.0"?>
<opencv_storage>
<stage2>
  <maxWeakCount>6</maxWeakCount>
  <stageThreshold>-1.9795771837234497e+00</stageThreshold>
  <weakClassifiers>
    <_>
      <internalNodes>
        0 -1 2470 4.6029514074325562e-01</internalNodes>
      <leafValues>
        -8.5447758436203003e-01 9.7196263074874878e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 31098 2.4096878245472908e-02</internalNodes>
      <leafValues>
        -7.9240477085113525e-01 5.4905551671981812e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 28600 5.6787680834531784e-02</internalNodes>
      <leafValues>
        -4.8850101232528687e-01 6.8545001745223999e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 46052 1.6291389474645257e-03</internalNodes>
      <leafValues>
        -6.8952018022537231e-01 4.2457360029220581e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 792 3.9953961968421936e-02</internalNodes>
      <leafValues>
        -5.5098271369934082e-01 4.7512009739875793e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 21545 -3.3731427043676376e-02</internalNodes>
      <leafValues>
        -9.8463690280914307e-01 2.8223505616188049e-01</leafValues></_></weakClassifiers></stage2>
</opencv_storage>
