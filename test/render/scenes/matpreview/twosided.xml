<!-- matpreview's preview object: different diffuse colours on the two sides. -->
<bsdf type="twosided">
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.7, 0.6, 0.2"/>
    </bsdf>
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.1, 0.2, 0.7"/>
    </bsdf>
</bsdf>
