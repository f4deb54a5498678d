<?xml version="1.0"?>
<opencv_storage>
<cascade>
  <stageType>BOOST</stageType>
  <featureType>HAAR</featureType>
  <height>16</height>
  <width>16</width>
  <stageParams>
    <boostType>GAB</boostType>
    <minHitRate>9.9500000476837158e-01</minHitRate>
    <maxFalseAlarm>5.0000000000000000e-01</maxFalseAlarm>
    <weightTrimRate>9.4999999999999996e-01</weightTrimRate>
    <maxDepth>1</maxDepth>
    <maxWeakCount>100</maxWeakCount></stageParams>
  <featureParams>
    <maxCatCount>0</maxCatCount>
    <featSize>1</featSize>
    <mode>ALL</mode></featureParams>
  <stageNum>3</stageNum>
  <stages>
    <_>
      <maxWeakCount>3</maxWeakCount>
      <stageThreshold>-1.0565927028656006e+00</stageThreshold>
      <weakClassifiers>
        <_>
          <internalNodes>
            0 -1 1 3.8345119357109070e-01</internalNodes>
          <leafValues>
            -9.0403068065643311e-01 9.6506547927856445e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 2 -1.2876324355602264e-01</internalNodes>
          <leafValues>
            8.5070556402206421e-01 -7.6395493745803833e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 3 5.4680589586496353e-02</internalNodes>
          <leafValues>
            -7.5433552265167236e-01 6.1140352487564087e-01</leafValues></_></weakClassifiers></_>
    <_>
      <maxWeakCount>5</maxWeakCount>
      <stageThreshold>-1.4758126735687256e+00</stageThreshold>
      <weakClassifiers>
        <_>
          <internalNodes>
            0 -1 4 4.3424448370933533e-01</internalNodes>
          <leafValues>
            -8.7855786085128784e-01 9.5515692234039307e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 11 -3.6765813827514648e-02</internalNodes>
          <leafValues>
            7.3422485589981079e-01 -7.3145937919616699e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 7 6.9384992122650146e-02</internalNodes>
          <leafValues>
            -5.0526219606399536e-01 7.5268584489822388e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 10 -4.0489854291081429e-03</internalNodes>
          <leafValues>
            -9.7587025165557861e-01 2.9807531833648682e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 6 7.3681939393281937e-03</internalNodes>
          <leafValues>
            3.4140619635581970e-01 -9.2769873142242432e-01</leafValues></_></weakClassifiers></_>
    <_>
      <maxWeakCount>6</maxWeakCount>
      <stageThreshold>-1.9795771837234497e+00</stageThreshold>
      <weakClassifiers>
        <_>
          <internalNodes>
            0 -1 1 4.6029514074325562e-01</internalNodes>
          <leafValues>
            -8.5447758436203003e-01 9.7196263074874878e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 9 2.4096878245472908e-02</internalNodes>
          <leafValues>
            -7.9240477085113525e-01 5.4905551671981812e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 8 5.6787680834531784e-02</internalNodes>
          <leafValues>
            -4.8850101232528687e-01 6.8545001745223999e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 12 1.6291389474645257e-03</internalNodes>
          <leafValues>
            -6.8952018022537231e-01 4.2457360029220581e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 0 3.9953961968421936e-02</internalNodes>
          <leafValues>
            -5.5098271369934082e-01 4.7512009739875793e-01</leafValues></_>
        <_>
          <internalNodes>
            0 -1 5 -3.3731427043676376e-02</internalNodes>
          <leafValues>
            -9.8463690280914307e-01 2.8223505616188049e-01</leafValues></_></weakClassifiers></_></stages>
  <features>
    <_>
      <rects>
        <_>
          0 1 9 6 -1.</_>
        <_>
          3 3 3 2 9.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          0 4 16 9 -1.</_>
        <_>
          4 4 8 9 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          0 10 13 6 -1.</_>
        <_>
          0 13 13 3 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          1 2 15 9 -1.</_>
        <_>
          1 5 15 3 3.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          3 0 10 16 -1.</_>
        <_>
          3 4 10 8 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          4 4 7 8 -1.</_>
        <_>
          4 8 7 4 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          4 5 10 4 -1.</_>
        <_>
          4 7 10 2 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          4 8 4 4 -1.</_>
        <_>
          4 8 4 2 2.</_></rects>
      <tilted>1</tilted></_>
    <_>
      <rects>
        <_>
          6 1 6 4 -1.</_>
        <_>
          6 3 6 2 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          6 9 1 6 -1.</_>
        <_>
          6 9 1 3 2.</_></rects>
      <tilted>1</tilted></_>
    <_>
      <rects>
        <_>
          11 5 2 4 -1.</_>
        <_>
          10 6 2 2 2.</_></rects>
      <tilted>1</tilted></_>
    <_>
      <rects>
        <_>
          11 5 4 6 -1.</_>
        <_>
          13 5 2 6 2.</_></rects>
      <tilted>0</tilted></_>
    <_>
      <rects>
        <_>
          11 7 4 2 -1.</_>
        <_>
          12 8 2 2 2.</_></rects>
      <tilted>1</tilted></_></features></cascade>
</opencv_storage>
