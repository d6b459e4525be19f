<!-- matpreview's preview object: gold and a white diffuse blended by a bitmap weight. -->
<bsdf type="blendbsdf">
    <texture type="bitmap" name="weight">
        <string name="filename" value="../../common/textures/noise_02.png"/>
    </texture>
    <bsdf type="conductor">
        <string name="material" value="Au"/>
    </bsdf>
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.8"/>
    </bsdf>
</bsdf>
